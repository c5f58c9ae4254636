#pragma once
/// @file
/// Mux: stacks several vector inputs into one vector.
///
/// @verbatim
///                +-----+
///   u0 [n0] ---->|     |
///   u1 [n1] ---->| Mux |---> y [n0 + n1 + ...]   y = [u0; u1; ...] (units of each input)
///   ...     ---->|     |
///                +-----+
/// @endverbatim
///
/// Direct feedthrough. The inverse is Demux with the same sizes.

#include <vector>

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class Mux final : public LeafSystem {
 public:
  /// One input per entry of `input_sizes` (each >= 0; at least one input).
  /// Throws std::invalid_argument naming the offending entry.
  explicit Mux(std::vector<int> input_sizes);

  const std::vector<int>& input_sizes() const { return sizes_; }
  /// Where input i starts in y.
  int offset(int i) const { return offsets_.at(static_cast<size_t>(i)); }

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  std::vector<int> sizes_;
  std::vector<int> offsets_;
};

}  // namespace spinner::systems
