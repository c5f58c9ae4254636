#include "spinner/diagrams/simulator/arkode_integrator.h"

#include <algorithm>
#include <cmath>

#include <arkode/arkode_arkstep.h>
#include <arkode/arkode_butcher_erk.h>
#include <arkode/arkode_erkstep.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>

#include "spinner/diagrams/simulator/internal/sundials_core.h"

namespace spinner::systems {
namespace {

const SundialsIntegrator::Api kErkStepApi = {
    "ERKStep", "ERKStepEvolve", "Reset", /*restart_zeroes_counters=*/false,
    ARK_ONE_STEP, ARK_TSTOP_RETURN, ARK_ROOT_RETURN,
    &ERKStepGetReturnFlagName, &ERKStepSetErrHandlerFn, /*init=*/nullptr, &ERKStepSetUserData,
    &ERKStepSStolerances, &ERKStepSVtolerances, &ERKStepSetMaxNumSteps, &ERKStepSetMaxStep,
    &ERKStepSetInitStep, &ERKStepRootInit, &ERKStepSetRootDirection, &ERKStepSetNoInactiveRootWarn,
    &ERKStepSetStopTime, &ERKStepEvolve, &ERKStepReset, &ERKStepGetRootInfo, &ERKStepGetLastStep,
    &ERKStepGetCurrentStep, &ERKStepFree,
};

const SundialsIntegrator::Api kArkStepApi = {
    "ARKStep", "ARKStepEvolve", "Reset", /*restart_zeroes_counters=*/false,
    ARK_ONE_STEP, ARK_TSTOP_RETURN, ARK_ROOT_RETURN,
    &ARKStepGetReturnFlagName, &ARKStepSetErrHandlerFn, /*init=*/nullptr, &ARKStepSetUserData,
    &ARKStepSStolerances, &ARKStepSVtolerances, &ARKStepSetMaxNumSteps, &ARKStepSetMaxStep,
    &ARKStepSetInitStep, &ARKStepRootInit, &ARKStepSetRootDirection, &ARKStepSetNoInactiveRootWarn,
    &ARKStepSetStopTime, &ARKStepEvolve, &ARKStepReset, &ARKStepGetRootInfo, &ARKStepGetLastStep,
    &ARKStepGetCurrentStep, &ARKStepFree,
};

// SUNDIALS 6.4.1 ERKStep takes the last stage's derivative as the next step's
// first stage (FSAL) whenever the last node c[s-1] is 1, even if the last row
// of A is not b, i.e. the last stage is not the new solution. For such tables
// (Verner 8_5_6, Fehlberg 13_7_8, Heun-Euler, ...) every step then starts from
// a wrong derivative and the method drops to order ~3 (Verner 6(5) with a
// fixed step converges as h^3). A step post-processing hook makes ERKStep
// evaluate the derivative at the new solution instead, which is what the
// table needs (s evaluations per step, not s - 1).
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

// Installed only so that ERKStep re-evaluates f(t, y) for tables it would
// wrongly treat as FSAL (see ReusesWrongFirstStage); changes nothing.
int PostStep(realtype /*t*/, N_Vector /*y*/, void* /*data*/) { return 0; }

ARKODE_ERKTableID ErkTable(ArkodeMethod method) {
  switch (method) {
    case ArkodeMethod::kDormandPrince: return ARKODE_DORMAND_PRINCE_7_4_5;
    case ArkodeMethod::kBogackiShampine: return ARKODE_BOGACKI_SHAMPINE_4_2_3;
    case ArkodeMethod::kVerner: return ARKODE_VERNER_8_5_6;
    case ArkodeMethod::kFehlberg45: return ARKODE_FEHLBERG_6_4_5;
    case ArkodeMethod::kFehlberg78: return ARKODE_FEHLBERG_13_7_8;
    case ArkodeMethod::kErk:
    case ArkodeMethod::kDirk: break;
  }
  return ARKODE_ERK_NONE;  // ERKStep's default table
}

}  // namespace

ArkodeIntegrator::ArkodeIntegrator(ArkodeMethod method, const VariableStepSettings& settings)
    : SundialsIntegrator(settings), method_(method) {
  ValidateVariableStepSettings(settings, name());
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

void ArkodeIntegrator::CreateSolver(Core* core) {
  // Workspace for RestartStep.
  core->local_error = core->NewVector();
  core->error_weight = core->NewVector();
  const double t0 = core->context().get_time();
  if (is_implicit()) {
    core->api = &kArkStepApi;
    core->mem = ARKStepCreate(nullptr, &Core::Rhs, t0, core->y, core->sunctx);
  } else {
    core->api = &kErkStepApi;
    core->mem = ERKStepCreate(&Core::Rhs, t0, core->y, core->sunctx);
  }
}

void ArkodeIntegrator::ConfigureSolver(Core* core) {
  bool post_step = false;
  if (is_implicit()) {
    // ESDIRK 4(3), 6 stages, L-stable, stage order 2 (Kennedy & Carpenter's
    // ARK4(3)6L[2]SA, implicit part). ARKODE 6.4's default 4th-order DIRK,
    // SDIRK_5_3_4, has stage order 1 and loses accuracy on stiff problems
    // (order reduction): on z' = -1e4 (z - cos t) at rtol 1e-6 it took 1100
    // steps where this table takes 63.
    core->Check(ARKStepSetTableNum(core->mem, ARKODE_ARK436L2SA_DIRK_6_3_4, ARKODE_ERK_NONE),
                "SetTableNum");
    core->jac = SUNDenseMatrix(core->n, core->n, core->sunctx);
    core->ls = SUNLinSol_Dense(core->y, core->jac, core->sunctx);
    core->Check(ARKStepSetLinearSolver(core->mem, core->ls, core->jac), "SetLinearSolver");
    // Rebuild the Newton matrix whenever the step size changes. ARKODE keeps a
    // step size while the controller asks for less than 1.5x growth, so this
    // costs a rebuild only when h really changes. With the default (rebuild
    // once gamma = h a_ii changed by 20%), a step shortened by ~10% to land on
    // a stop time kept the old matrix and the old convergence-rate estimate,
    // the Newton test passed after one iteration, and the step's error was
    // 30-100x the tolerance (on z' = -z, rtol 1e-6).
    core->Check(ARKStepSetDeltaGammaMax(core->mem, 1e-12), "SetDeltaGammaMax");
  } else {
    const ARKODE_ERKTableID table = ErkTable(method_);
    if (table != ARKODE_ERK_NONE) {
      core->Check(ERKStepSetTableNum(core->mem, table), "SetTableNum");
      post_step = ReusesWrongFirstStage(table);
    }
  }
  if (post_step) {
    // The hook's data is the user data, which is set before this.
    core->Check(is_implicit() ? ARKStepSetPostprocessStepFn(core->mem, &PostStep)
                              : ERKStepSetPostprocessStepFn(core->mem, &PostStep),
                "SetPostprocessStepFn");
  }
}

void ArkodeIntegrator::ReadCounters(const Core& core, SolverCounters* counters) {
  if (is_implicit()) {
    long nfe_explicit = 0;
    ARKStepGetNumRhsEvals(core.mem, &nfe_explicit, &counters->rhs_evals);
    ARKStepGetNumLinRhsEvals(core.mem, &counters->linear_rhs_evals);
    ARKStepGetNumErrTestFails(core.mem, &counters->error_test_failures);
    ARKStepGetNumNonlinSolvIters(core.mem, &counters->newton_iterations);
    ARKStepGetNumNonlinSolvConvFails(core.mem, &counters->convergence_failures);
    counters->rhs_evals += nfe_explicit;
  } else {
    ERKStepGetNumRhsEvals(core.mem, &counters->rhs_evals);
    ERKStepGetNumErrTestFails(core.mem, &counters->error_test_failures);
  }
}

double ArkodeIntegrator::RestartStep(const Core& core) {
  // The step the controller would take after the last one, from that step's
  // error estimate (an I controller: h (0.9 / |err|)^(1/(p+1)), within 0.2x
  // and 10x). ARKODE's own next step cannot be used: it has already been
  // clipped to the stop time, and at frequent events would ratchet down to
  // the remainders of the event intervals. 0 (ARKODE estimates) before the
  // first step.
  if (core.last_h <= 0.0) return 0.0;
  ARKodeButcherTable table = nullptr;
  if (is_implicit()) {
    ARKodeButcherTable explicit_table = nullptr;
    ARKStepGetCurrentButcherTables(core.mem, &table, &explicit_table);
    ARKStepGetEstLocalErrors(core.mem, core.local_error);
    ARKStepGetErrWeights(core.mem, core.error_weight);
  } else {
    ERKStepGetCurrentButcherTable(core.mem, &table);
    ERKStepGetEstLocalErrors(core.mem, core.local_error);
    ERKStepGetErrWeights(core.mem, core.error_weight);
  }
  const int p = table != nullptr && table->p > 0 ? table->p : 1;
  const double err = N_VWrmsNorm(core.local_error, core.error_weight);
  const double eta = err > 0.0 ? 0.9 * std::pow(err, -1.0 / (p + 1)) : 10.0;
  return std::min(core.last_h * std::clamp(eta, 0.2, 10.0), settings().max_step);
}

}  // namespace spinner::systems
