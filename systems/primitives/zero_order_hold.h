#pragma once
/// @file
/// ZeroOrderHold: samples its input periodically and holds it.
///
/// @verbatim
///             +---------------+
///   u [n] --->| ZeroOrderHold |---> y [n]   the last sample of u (units of u)
///             +---------------+
/// @endverbatim
///
/// Discrete state x [n] (zero, or set_initial_value, until the first sample).
/// At t_k = offset + k * period, k >= 0, a periodic discrete update sets
/// x <- u(t_k); y = x at all times. Under the Simulator the event at t_k runs
/// before anything is integrated past t_k, so for t in (t_k, t_k+1] the output
/// is u(t_k); at t_k itself it is u(t_k-1) until the event at t_k is handled
/// (AdvanceTo(t_k) leaves it pending, see simulator.h).
///
/// The output depends on the state only (OutputDependence::kStateOnly), so a
/// ZeroOrderHold breaks algebraic loops.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class DiscreteValues;

class ZeroOrderHold final : public LeafSystem {
 public:
  /// Throws std::invalid_argument unless 0 < period < inf, 0 <= offset < inf
  /// and size >= 1.
  ZeroOrderHold(double period, int size, double offset = 0.0);

  double period() const { return period_; }
  double offset() const { return offset_; }
  int size() const { return size_; }
  /// Sets the held value in `context` (this block's own context), e.g. the
  /// output before the first sample when offset > 0.
  void set_initial_value(Context* context, const Eigen::VectorXd& x) const;

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  void Sample(const Context& context, DiscreteValues* next) const;
  double period_;
  double offset_;
  int size_;
};

}  // namespace spinner::systems
