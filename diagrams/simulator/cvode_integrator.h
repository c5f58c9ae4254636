#pragma once
/// @file
/// CvodeIntegrator: SUNDIALS CVODE (variable order, variable step linear
/// multistep) behind the Integrator interface. Names "cvode-bdf", "cvode-adams".
/// What it shares with ArkodeIntegrator (set-up, the step, restarts, witnesses,
/// projection, errors) is SundialsIntegrator's; see there.
///
/// - BDF (orders 1-5, for stiff systems): Newton iteration with a dense
///   difference-quotient Jacobian (SUNMatrix dense + SUNLinSol dense).
/// - Adams-Moulton (orders 1-12, for smooth non-stiff systems): fixed-point
///   (functional) iteration. Chosen over Newton because Adams is the non-stiff
///   method: fixed-point iteration converges there without a Jacobian (no
///   n extra derivative evaluations per Jacobian, no O(n^3) factorization);
///   on a stiff system it fails with a convergence error, which says to use BDF.
///
/// One StepNoFurtherThan is one CVode call in CV_ONE_STEP mode with the stop
/// time set to the target, so it takes exactly one accepted internal step and
/// lands exactly on the target (CVODE then returns its interpolant at t_target,
/// within 4 unit roundoffs of its internal time).
///
/// Restarts (CVodeReInit from the context's time and state) reuse all memory,
/// but CVODE starts again at order 1: its first step is 0.2x the step it was
/// taking (VariableStepSettings::initial_step if set). Several notices at one
/// time cost one restart. Every order-1 step after a restart commits a local
/// error near the tolerance, so frequent restarts cost CVODE both steps and
/// accuracy; for systems with frequent discontinuities ARKODE restarts far
/// more cheaply.
///
/// Projection (System::HasStateProjection): by default the state written to
/// the context is projected after every accepted step (as for every method).
/// With VariableStepSettings::cvode_projection_function (BDF only; CVODE
/// refuses it with Adams), CVODE's projection interface (CVodeSetProjFn)
/// applies System::ProjectState to every corrected step before the error test,
/// and the correction enters CVODE's history (see the setting).
///
/// Witness functions are located by CVODE's root finding (CVodeRootInit).

#include <string>

#include "spinner/diagrams/simulator/sundials_integrator.h"

namespace spinner::systems {

enum class CvodeMethod { kBdf, kAdams };

class CvodeIntegrator final : public SundialsIntegrator {
 public:
  /// Throws std::invalid_argument if the settings are invalid (see
  /// ValidateVariableStepSettings); atol_per_state's size is checked in
  /// Initialize against the context.
  explicit CvodeIntegrator(CvodeMethod method,
                           const VariableStepSettings& settings = VariableStepSettings());
  ~CvodeIntegrator() override;

  /// "cvode-bdf" or "cvode-adams".
  std::string name() const override;
  CvodeMethod method() const { return method_; }

  /// The method order CVODE used in the last step (0 before the first).
  int last_order() const { return last_order_; }

 private:
  void CreateSolver(Core* core) override;
  void ConfigureSolver(Core* core) override;
  void ReadCounters(const Core& core, SolverCounters* counters) override;
  double RestartStep(const Core& core) override;

  CvodeMethod method_;
  int last_order_ = 0;
};

}  // namespace spinner::systems
