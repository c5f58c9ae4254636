#pragma once
/// @file
/// SundialsIntegrator: what CvodeIntegrator and ArkodeIntegrator share. It owns the SUNDIALS
/// context, the state wrapped as an N_Vector, the tolerances (scalar, or one absolute
/// tolerance per state), the root finding that locates witness crossings, the projection of
/// the state it writes to the context, the restarts and the error messages. A derived class
/// creates the solver, sets its method's own options (tables, linear or nonlinear solver) and
/// chooses the first step after a restart.
///
/// Initialize: the solver for the context's (t, x), with rtol and atol (or atol_per_state,
/// whose size must be the number of continuous states), max_steps_per_call, max_step and
/// initial_step, and one root function per witness (with its direction).
///
/// One StepNoFurtherThan(t_target):
/// @code
///   if the context changed since this integrator last wrote it (Context::epoch), or
///   Reinitialize() was called, or the last step ended at a witness crossing or an
///   over-large drift of the unprojected solution:
///     restart the solver from the context's (t, x), first step settings.initial_step,
///     or the derived class's RestartStep() if that is 0
///   one solver step in one-step mode with the stop time t_target: lands exactly on it
///   (SUNDIALS returns its interpolant there), or ends at a witness crossing
///   write (t, x) to the context; if the system has a state projection, project the
///   context's state and restart the solver when its own (unprojected) solution has
///   drifted further than sqrt(rtol) from the constraint
/// @endcode
/// Failures (convergence, error test, too much accuracy asked, ...) throw std::runtime_error
/// naming the integrator, the solver's function and flag name, the time and the solver's
/// message. An exception thrown by the system inside a callback (the right-hand side, a
/// witness) is carried across SUNDIALS and rethrown unchanged. After either, the context holds
/// the last accepted time and state, and the next step restarts the solver.
///
/// Steps allocate nothing (vectors and matrices are made in Initialize). SUNDIALS types stay
/// in the .cc files and in diagrams/simulator/internal/sundials_core.h, which is not installed.

#include <memory>

#include "spinner/diagrams/simulator/integrator.h"
#include "spinner/diagrams/simulator/integrator_factory.h"

namespace spinner::systems {

class SundialsIntegrator : public Integrator {
 public:
  ~SundialsIntegrator() override;

  const VariableStepSettings& settings() const { return settings_; }
  /// The size of the last accepted internal step (0 before the first).
  double last_step_size() const;
  /// Restarts made to bring the solver's own solution back to the projected state (see the
  /// file comment); not counted as reinitializations.
  long long projection_restarts() const;

  /// Internal (defined in internal/sundials_core.h): the SUNDIALS objects and the step state,
  /// and the table of the solver's functions that CVODE, ERKStep and ARKStep share.
  struct Core;
  struct Api;

 protected:
  /// The solver's cumulative counters, as SUNDIALS reports them.
  struct SolverCounters {
    long rhs_evals = 0;
    long linear_rhs_evals = 0;  ///< difference-quotient Jacobian evaluations
    long error_test_failures = 0;
    long convergence_failures = 0;
    long newton_iterations = 0;
  };

  /// Keeps the settings; the derived class validates them (it knows its name).
  explicit SundialsIntegrator(const VariableStepSettings& settings);

  /// Creates the solver for the core's state vector at the context's time: sets core->api
  /// and core->mem (nullptr if out of memory).
  virtual void CreateSolver(Core* core) = 0;
  /// Sets the method's own options, after the shared ones.
  virtual void ConfigureSolver(Core* core) = 0;
  /// Reads the solver's counters (called after every step and before a restart).
  virtual void ReadCounters(const Core& core, SolverCounters* counters) = 0;
  /// The first step after a restart, when settings().initial_step is 0 (0: the solver's own
  /// estimate).
  virtual double RestartStep(const Core& core) = 0;

 private:
  void DoInitialize() final;
  double DoStep(double t_target) final;
  void DoReinitialize() final;

  VariableStepSettings settings_;
  std::unique_ptr<Core> core_;
};

}  // namespace spinner::systems
