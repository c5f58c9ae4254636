#pragma once
/// @file
/// Gain: a matrix gain, y = D u.
///
/// @verbatim
///             +------+
///   u [m] --->| Gain |---> y [n]   y = D u, D is n x m (units of D times units of u)
///             +------+
/// @endverbatim
///
/// Direct feedthrough (y depends on u). Gain(k, n) is k times the n x n
/// identity and costs n multiplications, not n^2.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class Gain final : public LeafSystem {
 public:
  /// y = D u; the port sizes are D.cols() (u) and D.rows() (y). Throws
  /// std::invalid_argument if D is empty (a zero dimension) or not finite.
  explicit Gain(const Eigen::MatrixXd& D);
  /// y = k u with u, y of size n (>= 1); throws if n < 1 or k is not finite.
  Gain(double k, int n);

  /// The gain matrix (k * I for the scalar form).
  const Eigen::MatrixXd& get_D() const { return D_; }
  bool is_scalar() const { return scalar_; }

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  Eigen::MatrixXd D_;
  double k_ = 0.0;
  bool scalar_ = false;
};

}  // namespace spinner::systems
