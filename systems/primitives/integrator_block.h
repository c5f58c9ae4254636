#pragma once
/// @file
/// IntegratorBlock: a vector integrator, xdot = u, y = x.
///
/// @verbatim
///             +-----------------+
///   u [n] --->| IntegratorBlock |---> y [n]   y = x (units of u times seconds)
///             +-----------------+
/// @endverbatim
///
/// Continuous state x [n], all of kind z (neither position nor velocity),
/// x(t0) = the initial value (zero by default). The output depends on the
/// state only (OutputDependence::kStateOnly): an IntegratorBlock breaks
/// algebraic loops.
///
/// (Drake calls this block `Integrator`; in Spinner that name is the
/// numerical integrator of diagrams/simulator/integrator.h, in the same
/// namespace, hence the suffix.)

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class IntegratorBlock final : public LeafSystem {
 public:
  /// n integrators starting at zero; throws std::invalid_argument if n < 1.
  explicit IntegratorBlock(int n);
  /// Integrators starting at `initial` (size >= 1, finite) in every new context.
  explicit IntegratorBlock(const Eigen::VectorXd& initial);

  int size() const { return size_; }
  /// Sets x in `context`, this block's own context (from a diagram's context
  /// use Diagram::GetMutableSubsystemContext). Throws if the size differs or
  /// a value is not finite. Call Simulator::Initialize afterwards if a
  /// simulator was already initialized on this context.
  void set_initial_value(Context* context, const Eigen::VectorXd& x) const;

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  void DoCalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const override;
  int size_;
};

}  // namespace spinner::systems
