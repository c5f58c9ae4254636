#pragma once
/// @file
/// Adder: the signed sum of N vector inputs of one size.
///
/// @verbatim
///              +-------+
///   u0 [n] --->|       |
///   u1 [n] --->| Adder |---> y [n]   y = s0 u0 + s1 u1 + ... (units of the inputs)
///   ...    --->|       |
///              +-------+
/// @endverbatim
///
/// The signs s_i are +1 or -1 (all +1 by default): Adder({+1, -1}, n) is a
/// subtractor, y = u0 - u1. Direct feedthrough.

#include <vector>

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class Adder final : public LeafSystem {
 public:
  /// y = u0 + ... + u{num_inputs-1}. Throws std::invalid_argument if
  /// num_inputs < 1 or size < 1.
  Adder(int num_inputs, int size);
  /// y = sum_i signs[i] * u_i, one input per sign. Throws if there are no
  /// signs, a sign is neither +1 nor -1, or size < 1.
  Adder(std::vector<double> signs, int size);

  int size() const { return size_; }
  const std::vector<double>& signs() const { return signs_; }

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  std::vector<double> signs_;
  int size_;
};

}  // namespace spinner::systems
