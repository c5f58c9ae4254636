#include "spinner/diagrams/simulator/arkode_integrator.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <exception>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_butcher_erk.h>
#include <arkode/arkode_erkstep.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "spinner/diagrams/simulator/sundials_support.h"

namespace spinner::systems {
namespace {

using internal::View;

// SUNDIALS 6.4.1 ERKStep takes the last stage's derivative as the next step's
// first stage (FSAL) whenever the last node c[s-1] is 1, even if the last row
// of A is not b, i.e. the last stage is not the new solution. For such tables
// (Verner 8_5_6, Fehlberg 13_7_8, Heun-Euler, ...) every step then starts from
// a wrong derivative and the method drops to order ~3 (measured: Verner 6(5)
// with a fixed step converges as h^3). A step post-processing hook makes
// ERKStep evaluate the derivative at the new solution instead, which is what
// the table needs (s evaluations per step, not s - 1).
bool ReusesWrongFirstStage(ARKODE_ERKTableID id) {
  ARKodeButcherTable table = ARKodeButcherTable_LoadERK(id);
  if (table == nullptr) return false;
  const int s = table->stages;
  bool fsal = true;
  for (int j = 0; j < s; ++j) fsal = fsal && table->A[s - 1][j] == table->b[j];
  const bool affected = table->c[s - 1] == 1.0 && !fsal;
  ARKodeButcherTable_Free(table);
  return affected;
}

}  // namespace

struct ArkodeIntegrator::Impl {
  explicit Impl(ArkodeIntegrator* o) : owner(o) {}
  ~Impl() { Free(); }
  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  // ARKODE's counters as last read (Reset keeps counting).
  struct Counters {
    long nfe = 0, nfe_ls = 0, netf = 0, ncfn = 0, nni = 0;
  };

  void Free();
  std::string FlagName(int flag) const;
  void Check(int flag, const char* call) const;
  void Restart();
  double RestartStep();
  [[noreturn]] void Fail(int flag, double t);
  void UpdateStatistics();

  static int Rhs(double t, N_Vector y, N_Vector ydot, void* data);
  static int PostStep(double t, N_Vector y, void* data);
  static int Roots(double t, N_Vector y, double* g, void* data);
  static void OnError(int code, const char* module, const char* function, char* msg, void* data);

  ArkodeIntegrator* owner;
  bool implicit = false;
  SUNContext sunctx = nullptr;
  void* mem = nullptr;
  N_Vector y = nullptr;
  N_Vector atol = nullptr;
  SUNMatrix jac = nullptr;
  SUNLinearSolver ls = nullptr;
  int n = 0;
  bool project = false;     // the post-step hook projects (System::ProjectState)
  bool post_step = false;   // the hook is installed (projection or the FSAL fix)
  bool needs_restart = false;
  std::uint64_t written_epoch = 0;
  double last_t = 0.0;
  Eigen::VectorXd last_x;  // the last accepted state, restored on failure
  Counters last;
  double last_h = 0.0;
  N_Vector local_error = nullptr;  // workspace for the restart step size
  N_Vector error_weight = nullptr;
  std::vector<int> root_direction;  // per witness: +1 rising, -1 falling, 0 both
  std::vector<int> root_info;
  std::exception_ptr pending;
  std::string message;
};

int ArkodeIntegrator::Impl::Roots(double t, N_Vector y, double* g, void* data) {
  auto* self = static_cast<Impl*>(data);
  // An exception makes the solver return ARK_RTFUNC_FAIL; rethrown after.
  return internal::GuardCallback(&self->pending,
                                 [&] { self->owner->EvalWitnessesAt(t, N_VGetArrayPointer(y), g); });
}

void ArkodeIntegrator::Impl::Free() {
  if (mem != nullptr) {
    if (implicit) {
      ARKStepFree(&mem);
    } else {
      ERKStepFree(&mem);
    }
  }
  if (ls != nullptr) SUNLinSolFree(ls);
  if (jac != nullptr) SUNMatDestroy(jac);
  if (atol != nullptr) N_VDestroy(atol);
  if (local_error != nullptr) N_VDestroy(local_error);
  if (error_weight != nullptr) N_VDestroy(error_weight);
  if (y != nullptr) N_VDestroy(y);
  if (sunctx != nullptr) SUNContext_Free(&sunctx);
  mem = nullptr;
  ls = nullptr;
  jac = nullptr;
  atol = nullptr;
  local_error = nullptr;
  error_weight = nullptr;
  y = nullptr;
  sunctx = nullptr;
}

std::string ArkodeIntegrator::Impl::FlagName(int flag) const {
  char* name = implicit ? ARKStepGetReturnFlagName(flag) : ERKStepGetReturnFlagName(flag);
  std::string s = name != nullptr ? name : std::to_string(flag);
  std::free(name);  // malloc'ed by SUNDIALS
  return s;
}

void ArkodeIntegrator::Impl::Check(int flag, const char* call) const {
  if (flag >= 0) return;
  throw std::runtime_error("Integrator '" + owner->name() + "': " + call + " failed with " +
                           FlagName(flag) + (message.empty() ? "" : ": " + message));
}

int ArkodeIntegrator::Impl::Rhs(double t, N_Vector y, N_Vector ydot, void* data) {
  auto* self = static_cast<Impl*>(data);
  // An exception from the system makes the solver return ARK_RHSFUNC_FAIL; rethrown after.
  return internal::GuardCallback(&self->pending, [&] {
    self->owner->EvalDerivativesAt(t, N_VGetArrayPointer(y), N_VGetArrayPointer(ydot));
  });
}

int ArkodeIntegrator::Impl::PostStep(double /*t*/, N_Vector /*y*/, void* /*data*/) {
  // Installed only so that ERKStep re-evaluates f(t, y) for tables it would
  // wrongly treat as FSAL (see ReusesWrongFirstStage); changes nothing.
  return 0;
}

void ArkodeIntegrator::Impl::OnError(int code, const char* /*module*/, const char* function,
                                     char* msg, void* data) {
  internal::RecordSundialsMessage(&static_cast<Impl*>(data)->message, code, function, msg);
}

void ArkodeIntegrator::Impl::UpdateStatistics() {
  Counters now;
  if (implicit) {
    long nfe_explicit = 0;
    ARKStepGetNumRhsEvals(mem, &nfe_explicit, &now.nfe);
    ARKStepGetNumLinRhsEvals(mem, &now.nfe_ls);
    ARKStepGetNumErrTestFails(mem, &now.netf);
    ARKStepGetNumNonlinSolvIters(mem, &now.nni);
    ARKStepGetNumNonlinSolvConvFails(mem, &now.ncfn);
    now.nfe += nfe_explicit;
    ARKStepGetLastStep(mem, &last_h);
  } else {
    ERKStepGetNumRhsEvals(mem, &now.nfe);
    ERKStepGetNumErrTestFails(mem, &now.netf);
    ERKStepGetLastStep(mem, &last_h);
  }
  IntegratorStatistics& s = owner->mutable_statistics();
  s.rhs_evals += (now.nfe - last.nfe) + (now.nfe_ls - last.nfe_ls);
  s.error_test_failures += now.netf - last.netf;
  s.convergence_failures += now.ncfn - last.ncfn;
  s.newton_iterations += now.nni - last.nni;
  last = now;
}

void ArkodeIntegrator::Impl::Restart() {
  Context& c = owner->context();
  View(y) = c.get_continuous_state_vector();
  const double h0 = owner->settings_.initial_step > 0.0 ? owner->settings_.initial_step : RestartStep();
  if (implicit) {
    Check(ARKStepSetInitStep(mem, h0), "ARKStepSetInitStep");
    Check(ARKStepReset(mem, c.get_time(), y), "ARKStepReset");
  } else {
    Check(ERKStepSetInitStep(mem, h0), "ERKStepSetInitStep");
    Check(ERKStepReset(mem, c.get_time(), y), "ERKStepReset");
  }
  needs_restart = false;
}

double ArkodeIntegrator::Impl::RestartStep() {
  // The step the controller would take after the last one, from that step's
  // error estimate (an I controller: h (0.9 / |err|)^(1/(p+1)), within 0.2x
  // and 10x). ARKODE's own next step cannot be used: it has already been
  // clipped to the stop time, and at frequent events would ratchet down to
  // the remainders of the event intervals. 0 (ARKODE estimates) before the
  // first step.
  if (last_h <= 0.0) return 0.0;
  ARKodeButcherTable table = nullptr;
  if (implicit) {
    ARKodeButcherTable explicit_table = nullptr;
    ARKStepGetCurrentButcherTables(mem, &table, &explicit_table);
    ARKStepGetEstLocalErrors(mem, local_error);
    ARKStepGetErrWeights(mem, error_weight);
  } else {
    ERKStepGetCurrentButcherTable(mem, &table);
    ERKStepGetEstLocalErrors(mem, local_error);
    ERKStepGetErrWeights(mem, error_weight);
  }
  const int p = table != nullptr && table->p > 0 ? table->p : 1;
  const double err = N_VWrmsNorm(local_error, error_weight);
  const double eta = err > 0.0 ? 0.9 * std::pow(err, -1.0 / (p + 1)) : 10.0;
  return std::min(last_h * std::clamp(eta, 0.2, 10.0), owner->settings_.max_step);
}

void ArkodeIntegrator::Impl::Fail(int flag, double t) {
  Context& c = owner->context();
  c.SetTime(last_t);
  c.get_mutable_continuous_state_vector() = last_x;
  UpdateStatistics();
  needs_restart = true;
  written_epoch = c.epoch();
  if (pending) std::rethrow_exception(std::exchange(pending, nullptr));
  std::ostringstream os;
  os.precision(17);
  os << "Integrator '" << owner->name() << "': " << (implicit ? "ARKStepEvolve" : "ERKStepEvolve")
     << " failed with " << FlagName(flag) << " at t = " << t << " (stepping from t = " << last_t
     << ")";
  if (!message.empty()) os << ": " << message;
  throw std::runtime_error(os.str());
}

ArkodeIntegrator::ArkodeIntegrator(ArkodeMethod method, const VariableStepSettings& settings)
    : method_(method), settings_(settings), impl_(std::make_unique<Impl>(this)) {
  ValidateVariableStepSettings(settings_, name());
}

ArkodeIntegrator::~ArkodeIntegrator() = default;

std::string ArkodeIntegrator::name() const {
  switch (method_) {
    case ArkodeMethod::kErk: return "arkode-erk";
    case ArkodeMethod::kDormandPrince: return "arkode-dp";
    case ArkodeMethod::kBogackiShampine: return "arkode-bs";
    case ArkodeMethod::kVerner: return "arkode-verner";
    case ArkodeMethod::kFehlberg45: return "arkode-fehlberg45";
    case ArkodeMethod::kFehlberg78: return "arkode-fehlberg78";
    case ArkodeMethod::kDirk: return "arkode-dirk";
  }
  return "arkode-?";
}

double ArkodeIntegrator::last_step_size() const { return impl_->last_h; }

void ArkodeIntegrator::DoInitialize() {
  Impl& m = *impl_;
  m.Free();
  m.implicit = is_implicit();
  m.n = num_states();
  m.needs_restart = false;
  m.pending = nullptr;
  m.message.clear();
  m.message.reserve(512);
  m.last = Impl::Counters();
  m.last_h = 0.0;
  m.project = false;
  m.post_step = false;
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
  m.local_error = N_VNew_Serial(m.n, m.sunctx);
  m.error_weight = N_VNew_Serial(m.n, m.sunctx);
  if (m.y == nullptr || m.local_error == nullptr || m.error_weight == nullptr) {
    throw std::runtime_error("Integrator '" + name() + "': out of memory");
  }
  View(m.y) = c.get_continuous_state_vector();
  const double t0 = c.get_time();
  m.mem = m.implicit ? ARKStepCreate(nullptr, &Impl::Rhs, t0, m.y, m.sunctx)
                     : ERKStepCreate(&Impl::Rhs, t0, m.y, m.sunctx);
  if (m.mem == nullptr) throw std::runtime_error("Integrator '" + name() + "': out of memory");
  if (settings_.atol_per_state.size() != 0) {
    m.atol = N_VNew_Serial(m.n, m.sunctx);
    View(m.atol) = settings_.atol_per_state;
  }
  const bool finite_max_step = std::isfinite(settings_.max_step);
  if (m.implicit) {
    m.Check(ARKStepSetErrHandlerFn(m.mem, &Impl::OnError, &m), "ARKStepSetErrHandlerFn");
    m.Check(ARKStepSetUserData(m.mem, &m), "ARKStepSetUserData");
    m.Check(m.atol != nullptr ? ARKStepSVtolerances(m.mem, settings_.rtol, m.atol)
                              : ARKStepSStolerances(m.mem, settings_.rtol, settings_.atol),
            "ARKStepSStolerances");
    // ESDIRK 4(3), 6 stages, L-stable, stage order 2 (Kennedy & Carpenter's
    // ARK4(3)6L[2]SA, implicit part). ARKODE 6.4's default 4th-order DIRK,
    // SDIRK_5_3_4, has stage order 1 and loses accuracy on stiff problems
    // (order reduction): on z' = -1e4 (z - cos t) at rtol 1e-6 it took 1100
    // steps where this table takes 63.
    m.Check(ARKStepSetTableNum(m.mem, ARKODE_ARK436L2SA_DIRK_6_3_4, ARKODE_ERK_NONE),
            "ARKStepSetTableNum");
    m.jac = SUNDenseMatrix(m.n, m.n, m.sunctx);
    m.ls = SUNLinSol_Dense(m.y, m.jac, m.sunctx);
    m.Check(ARKStepSetLinearSolver(m.mem, m.ls, m.jac), "ARKStepSetLinearSolver");
    // Rebuild the Newton matrix whenever the step size changes. ARKODE keeps a
    // step size while the controller asks for less than 1.5x growth, so this
    // costs a rebuild only when h really changes. With the default (rebuild
    // once gamma = h a_ii changed by 20%), a step shortened by ~10% to land on
    // a stop time kept the old matrix and the old convergence-rate estimate,
    // the Newton test passed after one iteration, and the step's error was
    // 30-100x the tolerance (measured on z' = -z, rtol 1e-6).
    m.Check(ARKStepSetDeltaGammaMax(m.mem, 1e-12), "ARKStepSetDeltaGammaMax");
    m.Check(ARKStepSetMaxNumSteps(m.mem, settings_.max_steps_per_call), "ARKStepSetMaxNumSteps");
    if (finite_max_step) m.Check(ARKStepSetMaxStep(m.mem, settings_.max_step), "ARKStepSetMaxStep");
    m.Check(ARKStepSetInitStep(m.mem, settings_.initial_step), "ARKStepSetInitStep");
  } else {
    m.Check(ERKStepSetErrHandlerFn(m.mem, &Impl::OnError, &m), "ERKStepSetErrHandlerFn");
    m.Check(ERKStepSetUserData(m.mem, &m), "ERKStepSetUserData");
    m.Check(m.atol != nullptr ? ERKStepSVtolerances(m.mem, settings_.rtol, m.atol)
                              : ERKStepSStolerances(m.mem, settings_.rtol, settings_.atol),
            "ERKStepSStolerances");
    ARKODE_ERKTableID table = ARKODE_ERK_NONE;
    switch (method_) {
      case ArkodeMethod::kDormandPrince: table = ARKODE_DORMAND_PRINCE_7_4_5; break;
      case ArkodeMethod::kBogackiShampine: table = ARKODE_BOGACKI_SHAMPINE_4_2_3; break;
      case ArkodeMethod::kVerner: table = ARKODE_VERNER_8_5_6; break;
      case ArkodeMethod::kFehlberg45: table = ARKODE_FEHLBERG_6_4_5; break;
      case ArkodeMethod::kFehlberg78: table = ARKODE_FEHLBERG_13_7_8; break;
      case ArkodeMethod::kErk:
      case ArkodeMethod::kDirk: break;
    }
    if (table != ARKODE_ERK_NONE) {
      m.Check(ERKStepSetTableNum(m.mem, table), "ERKStepSetTableNum");
      m.post_step = ReusesWrongFirstStage(table);
    }
    m.Check(ERKStepSetMaxNumSteps(m.mem, settings_.max_steps_per_call), "ERKStepSetMaxNumSteps");
    if (finite_max_step) m.Check(ERKStepSetMaxStep(m.mem, settings_.max_step), "ERKStepSetMaxStep");
    m.Check(ERKStepSetInitStep(m.mem, settings_.initial_step), "ERKStepSetInitStep");
  }
  if (num_witnesses > 0) {
    // ARKODE's root finding locates the crossings on its own interpolant.
    m.root_direction.resize(static_cast<size_t>(num_witnesses));
    m.root_info.assign(static_cast<size_t>(num_witnesses), 0);
    for (int i = 0; i < num_witnesses; ++i) m.root_direction[static_cast<size_t>(i)] = witnesses()->direction(i);
    if (m.implicit) {
      m.Check(ARKStepRootInit(m.mem, num_witnesses, &Impl::Roots), "ARKStepRootInit");
      m.Check(ARKStepSetRootDirection(m.mem, m.root_direction.data()), "ARKStepSetRootDirection");
      m.Check(ARKStepSetNoInactiveRootWarn(m.mem), "ARKStepSetNoInactiveRootWarn");
    } else {
      m.Check(ERKStepRootInit(m.mem, num_witnesses, &Impl::Roots), "ERKStepRootInit");
      m.Check(ERKStepSetRootDirection(m.mem, m.root_direction.data()), "ERKStepSetRootDirection");
      m.Check(ERKStepSetNoInactiveRootWarn(m.mem), "ERKStepSetNoInactiveRootWarn");
    }
  }
  // Projection is applied to the state written to the context after each
  // step (see the header); the hook only serves the FSAL fix.
  m.project = system().HasStateProjection();
  if (m.post_step) {
    // The hook's data is the user data, which must be set first (above).
    m.Check(m.implicit ? ARKStepSetPostprocessStepFn(m.mem, &Impl::PostStep)
                       : ERKStepSetPostprocessStepFn(m.mem, &Impl::PostStep),
            "SetPostprocessStepFn");
  }
}

void ArkodeIntegrator::DoReinitialize() { impl_->needs_restart = true; }

double ArkodeIntegrator::DoStep(double t_target) {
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
  double t = m.last_t;
  int flag = 0;
  if (m.implicit) {
    m.Check(ARKStepSetStopTime(m.mem, t_target), "ARKStepSetStopTime");
    flag = ARKStepEvolve(m.mem, t_target, m.y, &t, ARK_ONE_STEP);
  } else {
    m.Check(ERKStepSetStopTime(m.mem, t_target), "ERKStepSetStopTime");
    flag = ERKStepEvolve(m.mem, t_target, m.y, &t, ARK_ONE_STEP);
  }
  if (m.pending || flag < 0) m.Fail(flag, t);
  if (flag == ARK_TSTOP_RETURN) t = t_target;
  if (flag == ARK_ROOT_RETURN) {
    // t is the crossing and y the state there; ARKODE itself is further on.
    m.Check(m.implicit ? ARKStepGetRootInfo(m.mem, m.root_info.data())
                       : ERKStepGetRootInfo(m.mem, m.root_info.data()),
            "GetRootInfo");
    for (size_t i = 0; i < m.root_info.size(); ++i) {
      if (m.root_info[i] != 0) mutable_triggered_witnesses().push_back(static_cast<int>(i));
    }
    m.needs_restart = true;  // continue from the crossing, not from ARKODE's tn
  }
  if (!(t <= t_target)) {
    throw std::logic_error("Integrator '" + name() + "': ARKODE stepped past the stop time");
  }
  c.SetTime(t);
  c.get_mutable_continuous_state_vector() = View(m.y);
  if (m.project) {
    // The context gets the projected state; ARKODE's own solution keeps its
    // stages (no re-evaluation after a modified y) and drifts within its
    // error control; restart from the projected state when the drift
    // reaches sqrt(rtol).
    const double error = system().CalcConstraintError(c);
    ApplyProjection();
    if (error > std::sqrt(settings_.rtol)) m.needs_restart = true;
  }
  m.UpdateStatistics();
  m.written_epoch = c.epoch();
  return t;
}

}  // namespace spinner::systems
