#include "spinner/diagrams/simulator/cvode_integrator.h"

#include <cvode/cvode.h>
#include <cvode/cvode_proj.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_dense.h>
#include <sunnonlinsol/sunnonlinsol_fixedpoint.h>

#include "spinner/diagrams/simulator/internal/sundials_core.h"

namespace spinner::systems {
namespace {

using internal::View;

const SundialsIntegrator::Api kCvodeApi = {
    "CVode", "CVode", "ReInit", /*restart_zeroes_counters=*/true,
    CV_ONE_STEP, CV_TSTOP_RETURN, CV_ROOT_RETURN,
    &CVodeGetReturnFlagName, &CVodeSetErrHandlerFn, &CVodeInit, &CVodeSetUserData,
    &CVodeSStolerances, &CVodeSVtolerances, &CVodeSetMaxNumSteps, &CVodeSetMaxStep,
    &CVodeSetInitStep, &CVodeRootInit, &CVodeSetRootDirection, &CVodeSetNoInactiveRootWarn,
    &CVodeSetStopTime, &CVode, &CVodeReInit, &CVodeGetRootInfo, &CVodeGetLastStep,
    &CVodeGetCurrentStep, &CVodeFree,
};

// After a restart CVODE's first step is this fraction of the step it was
// taking (order 1 instead of up to 5 or 12): of SUNDIALS' own first-step
// estimate and fractions 0.1 to 1, 0.2 took the fewest steps and derivative
// evaluations per restart on an oscillator restarted every 5 ms.
constexpr double kRestartStepFraction = 0.2;

// CVodeSetProjFn's callback: projects the corrected step ycur, returning the
// correction in corr (CVODE applies ycur + corr).
int Project(realtype t, N_Vector ycur, N_Vector corr, realtype /*eps*/, N_Vector /*err*/, void* data) {
  auto* core = static_cast<SundialsIntegrator::Core*>(data);
  // An exception makes CVODE return CV_PROJFUNC_FAIL; rethrown after.
  return internal::GuardCallback(&core->pending, [&] {
    Context& c = core->context();
    c.SetTime(t);
    c.get_mutable_continuous_state_vector() = View(ycur);
    core->ApplyProjection();  // records the violation, projects, counts
    View(corr) = c.get_continuous_state_vector() - View(ycur);
  });
}

}  // namespace

CvodeIntegrator::CvodeIntegrator(CvodeMethod method, const VariableStepSettings& settings)
    : SundialsIntegrator(settings), method_(method) {
  ValidateVariableStepSettings(settings, name());
}

CvodeIntegrator::~CvodeIntegrator() = default;

std::string CvodeIntegrator::name() const {
  return method_ == CvodeMethod::kBdf ? "cvode-bdf" : "cvode-adams";
}

void CvodeIntegrator::CreateSolver(Core* core) {
  last_order_ = 0;
  core->api = &kCvodeApi;
  core->mem = CVodeCreate(method_ == CvodeMethod::kBdf ? CV_BDF : CV_ADAMS, core->sunctx);
}

void CvodeIntegrator::ConfigureSolver(Core* core) {
  if (method_ == CvodeMethod::kBdf) {
    core->jac = SUNDenseMatrix(core->n, core->n, core->sunctx);
    core->ls = SUNLinSol_Dense(core->y, core->jac, core->sunctx);
    core->Check(CVodeSetLinearSolver(core->mem, core->ls, core->jac), "SetLinearSolver");
  } else {
    core->nls = SUNNonlinSol_FixedPoint(core->y, 0, core->sunctx);
    core->Check(CVodeSetNonlinearSolver(core->mem, core->nls), "SetNonlinearSolver");
  }
  if (core->project_output && method_ == CvodeMethod::kBdf && settings().cvode_projection_function) {
    core->Check(CVodeSetProjFn(core->mem, &Project), "SetProjFn");
    // The projection cannot project the error estimate (it would need the
    // constraint Jacobian), so CVODE must not ask it to.
    core->Check(CVodeSetProjErrEst(core->mem, SUNFALSE), "SetProjErrEst");
    core->project_output = false;
  }
}

void CvodeIntegrator::ReadCounters(const Core& core, SolverCounters* counters) {
  CVodeGetNumRhsEvals(core.mem, &counters->rhs_evals);
  CVodeGetNumErrTestFails(core.mem, &counters->error_test_failures);
  CVodeGetNumNonlinSolvConvFails(core.mem, &counters->convergence_failures);
  CVodeGetNumNonlinSolvIters(core.mem, &counters->newton_iterations);
  if (core.ls != nullptr) CVodeGetNumLinRhsEvals(core.mem, &counters->linear_rhs_evals);
  CVodeGetLastOrder(core.mem, &last_order_);
}

double CvodeIntegrator::RestartStep(const Core& core) {
  // A restart is at order 1, where the step CVODE was taking at a higher
  // order is too long.
  return kRestartStepFraction * core.restart_h;
}

}  // namespace spinner::systems
