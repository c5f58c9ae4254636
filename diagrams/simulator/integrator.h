#pragma once
/// @file
/// Integrator: advances a system's continuous state in its context.
///
/// The Simulator owns one and drives it like this:
/// @code
///   integrator.Initialize(system, &context);   // allocate all workspace
///   while (t < t_next_event)
///     t = integrator.StepNoFurtherThan(t_next_event);  // one step, lands exactly
///   integrator.Reinitialize();   // after an event changed the state or inputs
/// @endcode
/// `StepNoFurtherThan` takes one step of the method — a fixed step, or one
/// accepted step of an error-controlled method — never past `t_target`, and
/// lands exactly on it when it gets there. It reads the state from the
/// context, evaluates derivatives by writing trial times and states into the
/// context, and leaves the context at the new time and state. Methods with
/// history (multistep, FSAL) keep it across steps until Reinitialize().
/// Steps allocate nothing.

#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/framework/context.h"
#include "spinner/systems/framework/system.h"

namespace spinner::systems {

struct IntegratorStatistics {
  long long steps = 0;                 ///< accepted steps
  long long rhs_evals = 0;             ///< derivative evaluations
  long long error_test_failures = 0;   ///< rejected steps (error control)
  long long convergence_failures = 0;  ///< nonlinear solver failures (implicit methods)
  long long newton_iterations = 0;
  long long projections = 0;           ///< invariant projections applied
  long long reinitializations = 0;     ///< restarts after events
};

/// The zero-crossing (witness) functions an integrator must locate; the
/// Simulator provides them (see systems/framework/witness_function.h).
class WitnessSet {
 public:
  virtual ~WitnessSet() = default;
  virtual int size() const = 0;
  /// g_i, i < size(), at the context's current time and state.
  virtual void Eval(const Context& context, double* g) const = 0;
  /// True if going from g0 to g1 is a crossing witness i triggers on.
  virtual bool Triggers(int i, double g0, double g1) const = 0;
  /// +1 rising only, -1 falling only, 0 both (SUNDIALS' root-direction convention).
  virtual int direction(int i) const = 0;
};

class Integrator {
 public:
  virtual ~Integrator();
  Integrator(const Integrator&) = delete;
  Integrator& operator=(const Integrator&) = delete;

  /// A short name, e.g. "rk4".
  virtual std::string name() const = 0;

  /// Binds to `system` and its `context` (which must outlive the binding) and
  /// allocates workspace. Calling it again rebinds.
  void Initialize(const System& system, Context* context);
  bool is_initialized() const { return context_ != nullptr; }

  /// One step toward `t_target` (see the file comment). Returns the new time.
  double StepNoFurtherThan(double t_target);

  /// Tells the integrator that the state, or what the derivatives depend on,
  /// changed discontinuously at the current time.
  void Reinitialize();

  const IntegratorStatistics& statistics() const { return stats_; }
  void ResetStatistics() { stats_ = IntegratorStatistics(); }

  /// Witnesses to locate (nullptr: none). Set before Initialize.
  void set_witnesses(const WitnessSet* witnesses) { witnesses_ = witnesses; }
  /// After a step: the witnesses that crossed, the step having ended exactly
  /// at the (first) crossing. Empty if the step crossed none.
  const std::vector<int>& triggered_witnesses() const { return triggered_; }
  /// The largest invariant violation seen before a projection (see
  /// System::CalcConstraintError); 0 for systems without projection.
  double max_constraint_error() const { return max_constraint_error_; }

 protected:
  Integrator() = default;
  virtual void DoInitialize() {}
  virtual double DoStep(double t_target) = 0;
  virtual void DoReinitialize() {}

  /// xdot = f(t, x): writes t and x into the context, evaluates the system.
  void EvalDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x, Eigen::VectorXd* xdot);
  /// xdot = f at the context's current time and state.
  void EvalDerivativesAtContext(Eigen::VectorXd* xdot);
  /// For solvers with their own vectors (SUNDIALS callbacks): writes (t, x)
  /// into the context and evaluates f into xdot, or the witnesses into g.
  /// Arrays have num_states() (witnesses: witnesses()->size()) entries. The
  /// solver counts these evaluations itself.
  void EvalDerivativesAt(double t, const double* x, double* xdot);
  void EvalWitnessesAt(double t, const double* x, double* g);

  const System& system() const { return *system_; }
  Context& context() { return *context_; }
  int num_states() const { return num_states_; }
  IntegratorStatistics& mutable_statistics() { return stats_; }

  /// If the system has a state projection: measures the violation, projects
  /// the context's state and counts it. Returns true if it projected.
  bool ApplyProjection();

  const WitnessSet* witnesses() const { return witnesses_; }
  std::vector<int>& mutable_triggered_witnesses() { return triggered_; }
  /// g at the context's current time and state, into `g` (sized by the caller).
  void EvalWitnesses(Eigen::VectorXd* g) const;
  /// For methods without their own root finding. Given a step from
  /// (t0, x0, f0) to (t1, x1, f1) and the witness values g0 at its start,
  /// finds the earliest crossing on the step's cubic Hermite interpolant
  /// (Illinois iteration to round-off). If there is one, leaves the context
  /// at the crossing time and interpolated state, fills the triggered list
  /// and returns true; otherwise leaves the context at (t1, x1).
  bool LocateWitnessCrossing(double t0, const Eigen::VectorXd& x0, const Eigen::VectorXd& f0,
                             double t1, const Eigen::VectorXd& x1, const Eigen::VectorXd& f1,
                             const Eigen::VectorXd& g0);

 private:
  void HermiteState(double s, double t0, double t1, const Eigen::VectorXd& x0,
                    const Eigen::VectorXd& f0, const Eigen::VectorXd& x1,
                    const Eigen::VectorXd& f1);

  const System* system_ = nullptr;
  Context* context_ = nullptr;
  int num_states_ = 0;
  IntegratorStatistics stats_;
  const WitnessSet* witnesses_ = nullptr;
  std::vector<int> triggered_;
  double max_constraint_error_ = 0.0;
  Eigen::VectorXd g1_, g_trial_;
};

}  // namespace spinner::systems
