#pragma once
/// @file
/// Demux: splits one vector into consecutive pieces.
///
/// @verbatim
///                              +-------+---> y0 [n0]   y0 = u[0 : n0)
///   u [n0 + n1 + ...] -------->| Demux |---> y1 [n1]   y1 = u[n0 : n0 + n1)
///                              +-------+---> ...       (units of u)
/// @endverbatim
///
/// Direct feedthrough. The inverse is Mux with the same sizes.

#include <vector>

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class Demux final : public LeafSystem {
 public:
  /// One output per entry of `output_sizes` (each >= 0; at least one output).
  /// Throws std::invalid_argument naming the offending entry.
  explicit Demux(std::vector<int> output_sizes);

  const std::vector<int>& output_sizes() const { return sizes_; }
  /// Where output i starts in u.
  int offset(int i) const { return offsets_.at(static_cast<size_t>(i)); }

 private:
  std::vector<int> sizes_;
  std::vector<int> offsets_;
};

}  // namespace spinner::systems
