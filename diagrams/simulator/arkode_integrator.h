#pragma once
/// @file
/// ArkodeIntegrator: SUNDIALS ARKODE (adaptive one-step Runge-Kutta) behind
/// the Integrator interface. What it shares with CvodeIntegrator (set-up, the
/// step, restarts, witnesses, projection, errors) is SundialsIntegrator's; see
/// there.
///
/// | method            | name                | ARKODE table (stages_embedding_order) |
/// | ----------------- | ------------------- | ------------------------------------- |
/// | kErk              | "arkode-erk"        | ERKStep default: ZONNEVELD_5_3_4      |
/// | kDormandPrince    | "arkode-dp"         | DORMAND_PRINCE_7_4_5 (FSAL)           |
/// | kBogackiShampine  | "arkode-bs"         | BOGACKI_SHAMPINE_4_2_3 (FSAL)         |
/// | kVerner           | "arkode-verner"     | VERNER_8_5_6, order 6(5)              |
/// | kFehlberg45       | "arkode-fehlberg45" | FEHLBERG_6_4_5, order 5(4), 6 stages  |
/// | kFehlberg78       | "arkode-fehlberg78" | FEHLBERG_13_7_8, order 8(7)           |
/// | kDirk             | "arkode-dirk"       | ARKStep implicit ARK436L2SA_DIRK_6_3_4 |
///
/// SUNDIALS 6.4 ships no Verner 8(7) table; "arkode-verner" is its Verner
/// 6(5) pair and "arkode-fehlberg78" its 8th-order pair. "arkode-dirk" is an
/// L-stable ESDIRK 4(3) with stage order 2 (the implicit part of Kennedy and
/// Carpenter's ARK4(3)6L[2]SA), solved by Newton with a dense
/// difference-quotient Jacobian; ARKODE 6.4's default SDIRK_5_3_4 has stage
/// order 1 and took 17x more steps on a stiff test (z' = -1e4 (z - cos t)).
///
/// One StepNoFurtherThan is one ERKStepEvolve/ARKStepEvolve call in
/// ARK_ONE_STEP mode with the stop time set to the target: one accepted step,
/// landing exactly on the target (ARKODE returns its interpolant at t_target,
/// within 4 unit roundoffs of its internal time).
///
/// Restarts (ERKStepReset/ARKStepReset from the context's time and state) keep
/// all memory, options and counters. A one-step method has no history to
/// rebuild, so a restart does not ask ARKODE to estimate a first step: it
/// starts from the step the controller would take after the last one (from
/// that step's error estimate; VariableStepSettings::initial_step if set). So
/// a restart costs one derivative evaluation (the first stage, which an FSAL
/// method would otherwise reuse), and for "arkode-dirk" a Newton matrix
/// rebuild.
///
/// Projection (System::HasStateProjection): applied after every accepted step
/// to the state written to the context (what every block sees), as for CVODE.
/// ARKODE's own solution keeps its stages. Projecting ARKODE's solution itself
/// (its post-processing hook) would invalidate the FSAL stage at every
/// projected step, costing Dormand-Prince an evaluation per step for the same
/// errors.
///
/// Two SUNDIALS 6.4.1 defects are worked around (see the .cc): ERKStep reuses
/// the last stage as the next first stage whenever c_s = 1 even if the table
/// is not FSAL (Verner 8_5_6 and Fehlberg 13_7_8 then converge at order ~3);
/// and ARKStep keeps a stale Newton matrix when a step is shortened to land on
/// a stop time (errors 30-100x the tolerance on that step).
///
/// Witness functions are located by ARKODE's root finding (ERKStepRootInit /
/// ARKStepRootInit).

#include <string>

#include "spinner/diagrams/simulator/sundials_integrator.h"

namespace spinner::systems {

enum class ArkodeMethod {
  kErk,
  kDormandPrince,
  kBogackiShampine,
  kFehlberg45,
  kVerner,
  kFehlberg78,
  kDirk
};

class ArkodeIntegrator final : public SundialsIntegrator {
 public:
  /// Throws std::invalid_argument if the settings are invalid (see
  /// ValidateVariableStepSettings); atol_per_state's size is checked in
  /// Initialize against the context.
  explicit ArkodeIntegrator(ArkodeMethod method,
                            const VariableStepSettings& settings = VariableStepSettings());
  ~ArkodeIntegrator() override;

  /// See the table in the file comment.
  std::string name() const override;
  ArkodeMethod method() const { return method_; }
  /// True for the implicit (ARKStep) method.
  bool is_implicit() const { return method_ == ArkodeMethod::kDirk; }

 private:
  void CreateSolver(Core* core) override;
  void ConfigureSolver(Core* core) override;
  void ReadCounters(const Core& core, SolverCounters* counters) override;
  double RestartStep(const Core& core) override;

  ArkodeMethod method_;
};

}  // namespace spinner::systems
