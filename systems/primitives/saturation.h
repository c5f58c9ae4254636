#pragma once
/// @file
/// Saturation: clamps each element of its input to [min_i, max_i].
///
/// @verbatim
///             +------------+
///   u [n] --->| Saturation |---> y [n]   y_i = min(max(u_i, min_i), max_i) (units of u)
///             +------------+
/// @endverbatim
///
/// Limits may be infinite (no limit on that side); min_i <= max_i. A NaN
/// input element passes through as NaN (so a fault stays visible). Direct
/// feedthrough.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class Saturation final : public LeafSystem {
 public:
  /// Per-element limits of equal size (>= 1). Throws std::invalid_argument if
  /// the sizes differ, a limit is NaN, or min[i] > max[i] (naming i).
  Saturation(const Eigen::VectorXd& min, const Eigen::VectorXd& max);
  /// The same limits [min, max] for all n elements.
  Saturation(double min, double max, int n);

  int size() const { return static_cast<int>(min_.size()); }
  const Eigen::VectorXd& get_min() const { return min_; }
  const Eigen::VectorXd& get_max() const { return max_; }

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  Eigen::VectorXd min_;
  Eigen::VectorXd max_;
};

}  // namespace spinner::systems
