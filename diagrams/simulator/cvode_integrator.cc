#include "spinner/diagrams/simulator/cvode_integrator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <cvode/cvode.h>
#include <cvode/cvode_proj.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "spinner/diagrams/simulator/sundials_support.h"

namespace spinner::systems {
namespace {

using internal::View;

std::string FlagName(int flag) {
  char* name = CVodeGetReturnFlagName(flag);  // malloc'ed by SUNDIALS
  std::string s = name != nullptr ? name : std::to_string(flag);
  std::free(name);
  return s;
}

// After a restart CVODE's first step is this fraction of the step it was
// taking (order 1 instead of up to 5 or 12). Measured on an oscillator with a
// restart every 5 ms at rtol 1e-6 (BDF): SUNDIALS' own first-step estimate
// gave 3.6 steps and 11.9 derivative evaluations per restart, 1.0 gave 3.6
// and 11.0, 0.5 and 0.1 gave 3.0 and 8.0, 0.2 gave 3.0 and 7.5.
constexpr double kRestartStepFraction = 0.2;

}  // namespace

struct CvodeIntegrator::Impl {
  explicit Impl(CvodeIntegrator* o) : owner(o) {}
  ~Impl() { Free(); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // CVODE's counters, as last read (they restart from 0 after CVodeReInit).
  struct Counters {
    long nfe = 0, nfe_ls = 0, netf = 0, ncfn = 0, nni = 0;
  };

  void Free();
  void Check(int flag, const char* call) const;
  void Restart();
  [[noreturn]] void Fail(int flag, double t);
  void ProjectOutput();
  void UpdateStatistics();

  static int Rhs(double t, N_Vector y, N_Vector ydot, void* data);
  static int Project(double t, N_Vector ycur, N_Vector corr, double eps, N_Vector err, void* data);
  static int Roots(double t, N_Vector y, double* g, void* data);
  static void OnError(int code, const char* module, const char* function, char* msg, void* data);

  CvodeIntegrator* owner;
  SUNContext sunctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  N_Vector atol = nullptr;
  SUNMatrix jac = nullptr;
  SUNLinearSolver ls = nullptr;
  SUNNonlinearSolver nls = nullptr;
  int n = 0;
  bool project_in_cvode = false;  // BDF: CVodeSetProjFn
  bool project_output = false;    // Adams: after each step, see the header
  bool needs_restart = false;
  std::uint64_t written_epoch = 0;
  double last_t = 0.0;
  Eigen::VectorXd last_x;  // the last accepted state, restored on failure
  Counters last;
  long long projection_restarts = 0;
  double last_h = 0.0;
  double restart_h = 0.0;  // CVODE's step size before the last step (for restarts)
  int last_q = 0;
  std::vector<int> root_direction;  // per witness: +1 rising, -1 falling, 0 both
  std::vector<int> root_info;
  std::exception_ptr pending;  // thrown by the system inside a callback
  std::string message;         // CVODE's last error message
};

void CvodeIntegrator::Impl::Free() {
  if (mem != nullptr) CVodeFree(&mem);
  if (nls != nullptr) SUNNonlinSolFree(nls);
  if (ls != nullptr) SUNLinSolFree(ls);
  if (jac != nullptr) SUNMatDestroy(jac);
  if (atol != nullptr) N_VDestroy(atol);
  if (y != nullptr) N_VDestroy(y);
  if (sunctx != nullptr) SUNContext_Free(&sunctx);
  mem = nullptr;
  nls = nullptr;
  ls = nullptr;
  jac = nullptr;
  atol = nullptr;
  y = nullptr;
  sunctx = nullptr;
}

void CvodeIntegrator::Impl::Check(int flag, const char* call) const {
  if (flag >= 0) return;
  throw std::runtime_error("Integrator '" + owner->name() + "': " + call + " failed with " +
                           FlagName(flag) + (message.empty() ? "" : ": " + message));
}

int CvodeIntegrator::Impl::Rhs(double t, N_Vector y, N_Vector ydot, void* data) {
  auto* self = static_cast<Impl*>(data);
  // An exception from the system makes the solver return CV_RHSFUNC_FAIL; rethrown after.
  return internal::GuardCallback(&self->pending, [&] {
    self->owner->EvalDerivativesAt(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  });
}

int CvodeIntegrator::Impl::Project(double t, N_Vector ycur, N_Vector corr, double /*eps*/,
                                   N_Vector /*err*/, void* data) {
  auto* self = static_cast<Impl*>(data);
  try {
    Context& c = self->owner->context();
    c.SetTime(t);
    c.get_mutable_continuous_state_vector() = View(ycur);
    self->owner->ApplyProjection();  // records the violation, projects, counts
    // CVODE applies ycur + corr.
    View(corr) = c.get_continuous_state_vector() - View(ycur);
    return 0;
  } catch (...) {
    self->pending = std::current_exception();
    return -1;  // unrecoverable: CV_PROJFUNC_FAIL
  }
}

int CvodeIntegrator::Impl::Roots(double t, N_Vector y, double* g, void* data) {
  auto* self = static_cast<Impl*>(data);
  // An exception makes the solver return CV_RTFUNC_FAIL; rethrown after.
  return internal::GuardCallback(&self->pending,
                                 [&] { self->owner->EvalWitnessesAt(t, N_VGetArrayPointer(y), g); });
}

void CvodeIntegrator::Impl::OnError(int code, const char* /*module*/, const char* function,
                                    char* msg, void* data) {
  internal::RecordSundialsMessage(&static_cast<Impl*>(data)->message, code, function, msg);
}

void CvodeIntegrator::Impl::UpdateStatistics() {
  Counters now;
  CVodeGetNumRhsEvals(mem, &now.nfe);
  CVodeGetNumErrTestFails(mem, &now.netf);
  CVodeGetNumNonlinSolvConvFails(mem, &now.ncfn);
  CVodeGetNumNonlinSolvIters(mem, &now.nni);
  if (ls != nullptr) CVodeGetNumLinRhsEvals(mem, &now.nfe_ls);
  IntegratorStatistics& s = owner->mutable_statistics();
  s.rhs_evals += (now.nfe - last.nfe) + (now.nfe_ls - last.nfe_ls);
  s.error_test_failures += now.netf - last.netf;
  s.convergence_failures += now.ncfn - last.ncfn;
  s.newton_iterations += now.nni - last.nni;
  last = now;
  CVodeGetLastStep(mem, &last_h);
  CVodeGetLastOrder(mem, &last_q);
}

void CvodeIntegrator::Impl::Restart() {
  UpdateStatistics();  // before CVODE zeroes its counters
  Context& c = owner->context();
  View(y) = c.get_continuous_state_vector();
  // A restart is at order 1, where the step CVODE was taking at a higher
  // order is too long: start from a fraction of it (or the user's step).
  double h0 = owner->settings_.initial_step;
  if (h0 == 0.0) h0 = kRestartStepFraction * restart_h;
  Check(CVodeSetInitStep(mem, h0), "CVodeSetInitStep");
  Check(CVodeReInit(mem, c.get_time(), y), "CVodeReInit");
  // CVodeReInit zeroes the integrator's counters now, and the linear solver's
  // at the start of the next step.
  last = Counters();
  needs_restart = false;
}

void CvodeIntegrator::Impl::Fail(int flag, double t) {
  Context& c = owner->context();
  c.SetTime(last_t);
  c.get_mutable_continuous_state_vector() = last_x;
  UpdateStatistics();
  needs_restart = true;
  written_epoch = c.epoch();
  if (pending) std::rethrow_exception(std::exchange(pending, nullptr));
  std::ostringstream os;
  os.precision(17);
  os << "Integrator '" << owner->name() << "': CVode failed with " << FlagName(flag) << " at t = " << t
     << " (stepping from t = " << last_t << ")";
  if (!message.empty()) os << ": " << message;
  throw std::runtime_error(os.str());
}

void CvodeIntegrator::Impl::ProjectOutput() {
  // The context gets the projected state; CVODE's own solution drifts within
  // its error control. Restart from the projected state only when that drift
  // is large: at sqrt(rtol), not rtol, which restarted CVODE at nearly every
  // step (18,580 restarts in 27,873 steps on the spinning body at 1e-8, 660x
  // the derivative evaluations of a run without projection).
  const double error = owner->system().CalcConstraintError(owner->context());
  owner->ApplyProjection();
  if (error > std::sqrt(owner->settings_.rtol)) {
    needs_restart = true;
    ++projection_restarts;
  }
}

CvodeIntegrator::CvodeIntegrator(CvodeMethod method, const VariableStepSettings& settings)
    : method_(method), settings_(settings), impl_(std::make_unique<Impl>(this)) {
  ValidateVariableStepSettings(settings_, name());
}

CvodeIntegrator::~CvodeIntegrator() = default;

std::string CvodeIntegrator::name() const {
  return method_ == CvodeMethod::kBdf ? "cvode-bdf" : "cvode-adams";
}

double CvodeIntegrator::last_step_size() const { return impl_->last_h; }
int CvodeIntegrator::last_order() const { return impl_->last_q; }
long long CvodeIntegrator::projection_restarts() const { return impl_->projection_restarts; }

void CvodeIntegrator::DoInitialize() {
  Impl& m = *impl_;
  m.Free();
  m.n = num_states();
  m.needs_restart = false;
  m.pending = nullptr;
  m.message.clear();
  m.message.reserve(512);
  m.last = Impl::Counters();
  m.projection_restarts = 0;
  m.last_h = 0.0;
  m.restart_h = 0.0;
  m.last_q = 0;
  m.project_in_cvode = false;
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
  m.y = N_VNew_Serial(m.n, m.sunctx);
  m.mem = CVodeCreate(method_ == CvodeMethod::kBdf ? CV_BDF : CV_ADAMS, m.sunctx);
  if (m.y == nullptr || m.mem == nullptr) {
    throw std::runtime_error("Integrator '" + name() + "': out of memory creating CVODE");
  }
  m.Check(CVodeSetErrHandlerFn(m.mem, &Impl::OnError, &m), "CVodeSetErrHandlerFn");
  View(m.y) = c.get_continuous_state_vector();
  m.Check(CVodeInit(m.mem, &Impl::Rhs, c.get_time(), m.y), "CVodeInit");
  m.Check(CVodeSetUserData(m.mem, &m), "CVodeSetUserData");
  if (num_witnesses > 0) {
    // CVODE's root finding locates the crossings on its own interpolant.
    m.root_direction.resize(static_cast<size_t>(num_witnesses));
    m.root_info.assign(static_cast<size_t>(num_witnesses), 0);
    for (int i = 0; i < num_witnesses; ++i) m.root_direction[static_cast<size_t>(i)] = witnesses()->direction(i);
    m.Check(CVodeRootInit(m.mem, num_witnesses, &Impl::Roots), "CVodeRootInit");
    m.Check(CVodeSetRootDirection(m.mem, m.root_direction.data()), "CVodeSetRootDirection");
    m.Check(CVodeSetNoInactiveRootWarn(m.mem), "CVodeSetNoInactiveRootWarn");
  }
  if (settings_.atol_per_state.size() != 0) {
    m.atol = N_VNew_Serial(m.n, m.sunctx);
    View(m.atol) = settings_.atol_per_state;
    m.Check(CVodeSVtolerances(m.mem, settings_.rtol, m.atol), "CVodeSVtolerances");
  } else {
    m.Check(CVodeSStolerances(m.mem, settings_.rtol, settings_.atol), "CVodeSStolerances");
  }
  m.Check(CVodeSetMaxNumSteps(m.mem, settings_.max_steps_per_call), "CVodeSetMaxNumSteps");
  if (std::isfinite(settings_.max_step)) {
    m.Check(CVodeSetMaxStep(m.mem, settings_.max_step), "CVodeSetMaxStep");
  }
  m.Check(CVodeSetInitStep(m.mem, settings_.initial_step), "CVodeSetInitStep");
  if (method_ == CvodeMethod::kBdf) {
    m.jac = SUNDenseMatrix(m.n, m.n, m.sunctx);
    m.ls = SUNLinSol_Dense(m.y, m.jac, m.sunctx);
    m.Check(CVodeSetLinearSolver(m.mem, m.ls, m.jac), "CVodeSetLinearSolver");
  } else {
    m.nls = SUNNonlinSol_FixedPoint(m.y, 0, m.sunctx);
    m.Check(CVodeSetNonlinearSolver(m.mem, m.nls), "CVodeSetNonlinearSolver");
  }
  if (system().HasStateProjection()) {
    if (method_ == CvodeMethod::kBdf && settings_.cvode_projection_function) {
      m.Check(CVodeSetProjFn(m.mem, &Impl::Project), "CVodeSetProjFn");
      // The projection cannot project the error estimate (it would need the
      // constraint Jacobian), so CVODE must not ask it to.
      m.Check(CVodeSetProjErrEst(m.mem, SUNFALSE), "CVodeSetProjErrEst");
      m.project_in_cvode = true;
    } else {
      m.project_output = true;
    }
  }
}

void CvodeIntegrator::DoReinitialize() { impl_->needs_restart = true; }

double CvodeIntegrator::DoStep(double t_target) {
  Impl& m = *impl_;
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
  m.Check(CVodeSetStopTime(m.mem, t_target), "CVodeSetStopTime");
  double t = m.last_t;
  double h_wanted = 0.0;  // the step CVODE planned; it may shorten it to land on t_target
  CVodeGetCurrentStep(m.mem, &h_wanted);
  const int flag = CVode(m.mem, t_target, m.y, &t, CV_ONE_STEP);
  if (m.pending || flag < 0) m.Fail(flag, t);
  if (flag == CV_TSTOP_RETURN) {
    t = t_target;
    m.restart_h = std::max(h_wanted, t_target - m.last_t);
  } else if (flag == CV_ROOT_RETURN) {
    // t is the crossing and y the state there; CVODE itself is further on.
    m.Check(CVodeGetRootInfo(m.mem, m.root_info.data()), "CVodeGetRootInfo");
    for (size_t i = 0; i < m.root_info.size(); ++i) {
      if (m.root_info[i] != 0) mutable_triggered_witnesses().push_back(static_cast<int>(i));
    }
    m.needs_restart = true;  // continue from the crossing, not from CVODE's tn
    CVodeGetCurrentStep(m.mem, &m.restart_h);
  } else {
    CVodeGetCurrentStep(m.mem, &m.restart_h);
  }
  if (!(t <= t_target)) {
    throw std::logic_error("Integrator '" + name() + "': CVode stepped past the stop time");
  }
  c.SetTime(t);
  c.get_mutable_continuous_state_vector() = View(m.y);
  if (m.project_output) m.ProjectOutput();
  m.UpdateStatistics();
  m.written_epoch = c.epoch();
  return t;
}

}  // namespace spinner::systems
