#pragma once
/// @file
/// CvodeIntegrator: SUNDIALS CVODE (variable order, variable step linear
/// multistep) behind the Integrator interface. Names "cvode-bdf", "cvode-adams".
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
/// Restarts: Reinitialize() marks the solver for a restart (CVodeReInit from
/// the context's time and state) that happens at the next step, so several
/// notices at one time cost one restart. The integrator also restarts on its
/// own if the context changed since it last wrote it (Context::epoch(): the
/// state, time or anything else edited by hand or by an event). A restart
/// reuses all memory, but CVODE starts again at order 1, from 0.2x the step it
/// was taking (VariableStepSettings::initial_step if set). Measured on an
/// oscillator at rtol 1e-6 with a restart every 5 ms: 3 steps and 7.5
/// (BDF) or 6 (Adams) derivative evaluations per 5 ms instead of 1 and 1,
/// and, since every order-1 step commits a local error near the tolerance,
/// a global error 1000x (BDF) or 100x (Adams) larger. For systems with
/// frequent discontinuities ARKODE restarts far more cheaply.
///
/// Projection (System::HasStateProjection): by default the integrator
/// projects the state it writes to the context after every accepted step,
/// which leaves CVODE's history unprojected: the internal solution drifts as
/// an unprojected one would (within the error tolerance), and when its
/// constraint error exceeds sqrt(rtol) the integrator restarts CVODE from the
/// projected state. With VariableStepSettings::cvode_projection_function (BDF
/// only; CVODE refuses it with Adams), CVODE's projection interface
/// (CVodeSetProjFn) applies System::ProjectState to every corrected step
/// before the error test and the correction enters CVODE's history; it
/// measured less accurate (see the setting). Either way
/// Integrator::max_constraint_error() is the largest constraint error seen
/// before a projection.
///
/// Failures (convergence, error test, too much accuracy asked, ...) throw
/// std::runtime_error naming the integrator, CVODE's flag name, the time and
/// CVODE's message. An exception thrown by the system inside the right-hand
/// side (e.g. the NaN check of System::CalcTimeDerivatives) is carried across
/// CVODE and rethrown unchanged. After either, the context holds the last
/// accepted time and state and the next step restarts CVODE.
///
/// Witness functions (Integrator::set_witnesses) are located by CVODE's root
/// finding (CVodeRootInit, with each witness's direction): a step that
/// crosses one ends at the crossing and the next step restarts there.
///
/// Steps allocate nothing (N_Vectors and matrices are made in Initialize).
/// SUNDIALS types stay in the .cc file.

#include <memory>
#include <string>

#include "spinner/diagrams/simulator/integrator.h"
#include "spinner/diagrams/simulator/integrator_factory.h"

namespace spinner::systems {

enum class CvodeMethod { kBdf, kAdams };

class CvodeIntegrator final : public Integrator {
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
  const VariableStepSettings& settings() const { return settings_; }

  /// The size of the last accepted internal step (0 before the first).
  double last_step_size() const;
  /// The method order CVODE used in the last step (0 before the first).
  int last_order() const;
  /// Restarts of CVODE made to put its Adams history back on the manifold
  /// (see the file comment); not counted as reinitializations.
  long long projection_restarts() const;

 private:
  void DoInitialize() override;
  double DoStep(double t_target) override;
  void DoReinitialize() override;

  struct Impl;
  CvodeMethod method_;
  VariableStepSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spinner::systems
