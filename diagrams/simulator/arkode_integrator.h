#pragma once
/// @file
/// ArkodeIntegrator: SUNDIALS ARKODE (adaptive one-step Runge-Kutta) behind
/// the Integrator interface.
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
/// Restarts: Reinitialize() (or a change of the context since the integrator
/// last wrote it, detected by Context::epoch()) makes the next step restart
/// ARKODE from the context's time and state with ERKStepReset/ARKStepReset,
/// which keeps all memory, options and counters. A one-step method has no
/// history to rebuild, so the restart does not ask ARKODE to estimate a first
/// step: it starts from the step the controller would take after the last one
/// (from that step's error estimate; VariableStepSettings::initial_step if
/// set). So a restart costs one derivative evaluation (the first stage, which
/// an FSAL method would otherwise reuse), and for "arkode-dirk" a Newton
/// matrix rebuild. Measured with a restart every 5 ms: the same steps as
/// without restarts, +1 evaluation per restart (ERK) or +7.5 (DIRK, 2 states).
///
/// Projection (System::HasStateProjection): applied after every accepted step
/// to the state written to the context (what every block sees), as for CVODE.
/// ARKODE's own solution keeps its stages and drifts within its error
/// control; when its constraint error reaches sqrt(rtol) the integrator
/// restarts ARKODE from the projected state. Projecting ARKODE's solution
/// itself (its post-processing hook) was measured first: the same errors,
/// but every projected step invalidates the FSAL stage, so Dormand-Prince
/// took 14-17% more derivative evaluations on the spinning rigid body of the
/// accuracy study. Integrator::max_constraint_error() is the largest
/// constraint error seen before a projection.
///
/// Two SUNDIALS 6.4.1 defects are worked around (see the .cc): ERKStep reuses
/// the last stage as the next first stage whenever c_s = 1 even if the table
/// is not FSAL (Verner 8_5_6 and Fehlberg 13_7_8 then converge at order ~3);
/// and ARKStep keeps a stale Newton matrix when a step is shortened to land on
/// a stop time (errors 30-100x the tolerance on that step).
///
/// Failures throw std::runtime_error naming the integrator, ARKODE's flag name,
/// the time and ARKODE's message; exceptions thrown by the system in the
/// right-hand side are carried across ARKODE and rethrown unchanged. After
/// either, the context holds the last accepted time and state.
///
/// Witness functions (Integrator::set_witnesses) are located by ARKODE's root
/// finding (ERKStepRootInit / ARKStepRootInit, with each witness's
/// direction): a step that crosses one ends at the crossing and the next step
/// restarts there.
///
/// Steps allocate nothing. SUNDIALS types stay in the .cc file.

#include <memory>
#include <string>

#include "spinner/diagrams/simulator/integrator.h"
#include "spinner/diagrams/simulator/integrator_factory.h"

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

class ArkodeIntegrator final : public Integrator {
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
  const VariableStepSettings& settings() const { return settings_; }
  /// True for the implicit (ARKStep) method.
  bool is_implicit() const { return method_ == ArkodeMethod::kDirk; }

  /// The size of the last accepted step (0 before the first).
  double last_step_size() const;

 private:
  void DoInitialize() override;
  double DoStep(double t_target) override;
  void DoReinitialize() override;

  struct Impl;
  ArkodeMethod method_;
  VariableStepSettings settings_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spinner::systems
