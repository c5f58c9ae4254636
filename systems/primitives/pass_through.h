#pragma once
/// @file
/// PassThrough: y = u.
///
/// @verbatim
///             +-------------+
///   u [n] --->| PassThrough |---> y [n]   y = u (units of u)
///             +-------------+
/// @endverbatim
///
/// Direct feedthrough: a loop of PassThroughs is an algebraic loop.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class PassThrough final : public LeafSystem {
 public:
  /// Throws std::invalid_argument if n < 1.
  explicit PassThrough(int n);
  int size() const { return size_; }

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  int size_;
};

}  // namespace spinner::systems
