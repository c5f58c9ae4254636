#include "spinner/diagrams/simulator/sundials_integrator.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "spinner/diagrams/simulator/internal/sundials_core.h"

namespace spinner::systems {

using internal::View;

// --- Core ------------------------------------------------------------------------------

void SundialsIntegrator::Core::Free() {
  if (mem != nullptr) api->free(&mem);
  if (nls != nullptr) SUNNonlinSolFree(nls);
  if (ls != nullptr) SUNLinSolFree(ls);
  if (jac != nullptr) SUNMatDestroy(jac);
  for (N_Vector* v : {&atol, &local_error, &error_weight, &y}) {
    if (*v != nullptr) N_VDestroy(*v);
    *v = nullptr;
  }
  if (sunctx != nullptr) SUNContext_Free(&sunctx);
  mem = nullptr;
  nls = nullptr;
  ls = nullptr;
  jac = nullptr;
  sunctx = nullptr;
}

std::string SundialsIntegrator::Core::FlagName(int flag) const {
  char* name = api->get_return_flag_name(flag);  // malloc'ed by SUNDIALS
  std::string s = name != nullptr ? name : std::to_string(flag);
  std::free(name);
  return s;
}

void SundialsIntegrator::Core::Check(int flag, const char* call) const {
  if (flag >= 0) return;
  throw std::runtime_error("Integrator '" + owner->name() + "': " + api->prefix + call +
                           " failed with " + FlagName(flag) + (message.empty() ? "" : ": " + message));
}

N_Vector SundialsIntegrator::Core::NewVector() {
  N_Vector v = N_VNew_Serial(n, sunctx);
  if (v == nullptr) throw std::runtime_error("Integrator '" + owner->name() + "': out of memory");
  return v;
}

int SundialsIntegrator::Core::Rhs(realtype t, N_Vector y, N_Vector ydot, void* data) {
  auto* self = static_cast<Core*>(data);
  // An exception from the system makes the solver fail (RHSFUNC_FAIL); rethrown after.
  return internal::GuardCallback(&self->pending, [&] {
    self->owner->EvalDerivativesAt(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  });
}

int SundialsIntegrator::Core::Roots(realtype t, N_Vector y, realtype* g, void* data) {
  auto* self = static_cast<Core*>(data);
  // An exception makes the solver fail (RTFUNC_FAIL); rethrown after.
  return internal::GuardCallback(&self->pending,
                                 [&] { self->owner->EvalWitnessesAt(t, N_VGetArrayPointer(y), g); });
}

void SundialsIntegrator::Core::OnError(int code, const char* /*module*/, const char* function,
                                       char* msg, void* data) {
  // Keeps the first error of a call (a warning only if nothing else was said); never throws.
  std::string* message = &static_cast<Core*>(data)->message;
  try {
    if (code < 0 || message->empty()) {
      message->assign(function != nullptr ? function : "?");
      message->append(": ");
      message->append(msg != nullptr ? msg : "");
    }
  } catch (...) {
    // Out of memory while recording a message: the flag still reports the failure.
  }
}

void SundialsIntegrator::Core::UpdateStatistics() {
  SolverCounters now;
  owner->ReadCounters(*this, &now);
  IntegratorStatistics& s = owner->mutable_statistics();
  s.rhs_evals += (now.rhs_evals - last.rhs_evals) + (now.linear_rhs_evals - last.linear_rhs_evals);
  s.error_test_failures += now.error_test_failures - last.error_test_failures;
  s.convergence_failures += now.convergence_failures - last.convergence_failures;
  s.newton_iterations += now.newton_iterations - last.newton_iterations;
  last = now;
  api->get_last_step(mem, &last_h);
}

void SundialsIntegrator::Core::Restart() {
  if (api->restart_zeroes_counters) UpdateStatistics();  // before the solver zeroes them
  Context& c = context();
  View(y) = c.get_continuous_state_vector();
  double h0 = settings().initial_step;
  if (h0 == 0.0) h0 = owner->RestartStep(*this);
  Check(api->set_init_step(mem, h0), "SetInitStep");
  Check(api->restart(mem, c.get_time(), y), api->restart_name);
  // CVodeReInit zeroes the integrator's counters now, and the linear solver's at the start
  // of the next step.
  if (api->restart_zeroes_counters) last = SolverCounters();
  needs_restart = false;
}

void SundialsIntegrator::Core::Fail(int flag, double t) {
  Context& c = context();
  c.SetTime(last_t);
  c.get_mutable_continuous_state_vector() = last_x;
  UpdateStatistics();
  needs_restart = true;
  written_epoch = c.epoch();
  if (pending) std::rethrow_exception(std::exchange(pending, nullptr));
  std::ostringstream os;
  os.precision(17);
  os << "Integrator '" << owner->name() << "': " << api->step_name << " failed with " << FlagName(flag)
     << " at t = " << t << " (stepping from t = " << last_t << ")";
  if (!message.empty()) os << ": " << message;
  throw std::runtime_error(os.str());
}

void SundialsIntegrator::Core::ProjectOutput() {
  // The context gets the projected state; the solver's own solution drifts within its error
  // control. Restarting it from the projected state whenever the drift exceeds rtol would
  // restart it at nearly every step; sqrt(rtol) keeps the drift small at a few restarts.
  const double error = system().CalcConstraintError(context());
  ApplyProjection();
  if (error > std::sqrt(settings().rtol)) {
    needs_restart = true;
    ++projection_restarts;
  }
}

// --- SundialsIntegrator -------------------------------------------------------------------

SundialsIntegrator::SundialsIntegrator(const VariableStepSettings& settings)
    : settings_(settings), core_(std::make_unique<Core>(this)) {}

SundialsIntegrator::~SundialsIntegrator() = default;

double SundialsIntegrator::last_step_size() const { return core_->last_h; }
long long SundialsIntegrator::projection_restarts() const { return core_->projection_restarts; }

void SundialsIntegrator::DoInitialize() {
  Core& m = *core_;
  m.Free();
  m.n = num_states();
  m.needs_restart = false;
  m.pending = nullptr;
  m.message.clear();
  m.message.reserve(512);
  m.last = SolverCounters();
  m.projection_restarts = 0;
  m.last_h = 0.0;
  m.restart_h = 0.0;
  m.project_output = false;
  m.last_x.resize(m.n);
  Context& c = context();
  m.written_epoch = c.epoch();
  const int num_witnesses = witnesses() != nullptr ? witnesses()->size() : 0;
  if (m.n == 0 && num_witnesses > 0) {
    throw std::logic_error("Integrator '" + name() + "': system '" + system().GetPathName() +
                           "' declares witness functions but has no continuous state");
  }
  if (m.n == 0) return;
  if (settings_.atol_per_state.size() != 0 && settings_.atol_per_state.size() != m.n) {
    throw std::invalid_argument("Integrator '" + name() + "': atol_per_state has " +
                                std::to_string(settings_.atol_per_state.size()) +
                                " entries but system '" + system().GetPathName() + "' has " +
                                std::to_string(m.n) + " continuous states");
  }
  if (SUNContext_Create(nullptr, &m.sunctx) != 0) {
    throw std::runtime_error("Integrator '" + name() + "': SUNContext_Create failed");
  }
  m.y = m.NewVector();
  View(m.y) = c.get_continuous_state_vector();
  CreateSolver(&m);
  if (m.mem == nullptr) throw std::runtime_error("Integrator '" + name() + "': out of memory creating the solver");
  const Api& api = *m.api;
  m.Check(api.set_err_handler_fn(m.mem, &Core::OnError, &m), "SetErrHandlerFn");
  if (api.init != nullptr) m.Check(api.init(m.mem, &Core::Rhs, c.get_time(), m.y), "Init");
  m.Check(api.set_user_data(m.mem, &m), "SetUserData");
  if (settings_.atol_per_state.size() != 0) {
    m.atol = m.NewVector();
    View(m.atol) = settings_.atol_per_state;
    m.Check(api.sv_tolerances(m.mem, settings_.rtol, m.atol), "SVtolerances");
  } else {
    m.Check(api.ss_tolerances(m.mem, settings_.rtol, settings_.atol), "SStolerances");
  }
  m.Check(api.set_max_num_steps(m.mem, settings_.max_steps_per_call), "SetMaxNumSteps");
  if (std::isfinite(settings_.max_step)) m.Check(api.set_max_step(m.mem, settings_.max_step), "SetMaxStep");
  m.Check(api.set_init_step(m.mem, settings_.initial_step), "SetInitStep");
  if (num_witnesses > 0) {
    // The solver's root finding locates the crossings on its own interpolant.
    m.root_direction.resize(static_cast<size_t>(num_witnesses));
    m.root_info.assign(static_cast<size_t>(num_witnesses), 0);
    for (int i = 0; i < num_witnesses; ++i) m.root_direction[static_cast<size_t>(i)] = witnesses()->direction(i);
    m.Check(api.root_init(m.mem, num_witnesses, &Core::Roots), "RootInit");
    m.Check(api.set_root_direction(m.mem, m.root_direction.data()), "SetRootDirection");
    m.Check(api.set_no_inactive_root_warn(m.mem), "SetNoInactiveRootWarn");
  }
  m.project_output = system().HasStateProjection();
  ConfigureSolver(&m);
}

void SundialsIntegrator::DoReinitialize() { core_->needs_restart = true; }

double SundialsIntegrator::DoStep(double t_target) {
  Core& m = *core_;
  Context& c = context();
  if (m.n == 0) {
    c.SetTime(t_target);
    m.written_epoch = c.epoch();
    return t_target;
  }
  if (c.epoch() != m.written_epoch && !m.needs_restart) {
    // Someone changed the context since the last step: restart from it.
    m.needs_restart = true;
    ++mutable_statistics().reinitializations;
  }
  if (m.needs_restart) m.Restart();
  m.last_t = c.get_time();
  m.last_x = c.get_continuous_state_vector();
  m.message.clear();
  const Api& api = *m.api;
  m.Check(api.set_stop_time(m.mem, t_target), "SetStopTime");
  double t = m.last_t;
  double h_wanted = 0.0;  // the step the solver planned; it may shorten it to land on t_target
  api.get_current_step(m.mem, &h_wanted);
  const int flag = api.step(m.mem, t_target, m.y, &t, api.one_step);
  if (m.pending || flag < 0) m.Fail(flag, t);
  if (flag == api.tstop_return) {
    t = t_target;
    m.restart_h = std::max(h_wanted, t_target - m.last_t);
  } else if (flag == api.root_return) {
    // t is the crossing and y the state there; the solver itself is further on.
    m.Check(api.get_root_info(m.mem, m.root_info.data()), "GetRootInfo");
    for (size_t i = 0; i < m.root_info.size(); ++i) {
      if (m.root_info[i] != 0) mutable_triggered_witnesses().push_back(static_cast<int>(i));
    }
    m.needs_restart = true;  // continue from the crossing, not from the solver's tn
    api.get_current_step(m.mem, &m.restart_h);
  } else {
    api.get_current_step(m.mem, &m.restart_h);
  }
  if (!(t <= t_target)) {
    throw std::logic_error("Integrator '" + name() + "': " + api.step_name + " stepped past the stop time");
  }
  c.SetTime(t);
  c.get_mutable_continuous_state_vector() = View(m.y);
  if (m.project_output) m.ProjectOutput();
  m.UpdateStatistics();
  m.written_epoch = c.epoch();
  return t;
}

}  // namespace spinner::systems
