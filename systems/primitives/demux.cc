#include "spinner/systems/primitives/demux.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace spinner::systems {

Demux::Demux(std::vector<int> output_sizes) : sizes_(std::move(output_sizes)) {
  if (sizes_.empty()) {
    throw std::invalid_argument("Demux: it has zero outputs; give at least one output size");
  }
  int total = 0;
  for (size_t i = 0; i < sizes_.size(); ++i) {
    if (sizes_[i] < 0) {
      throw std::invalid_argument("Demux: the size of output y" + std::to_string(i) +
                                  " is negative (" + std::to_string(sizes_[i]) + ")");
    }
    offsets_.push_back(total);
    total += sizes_[i];
  }
  DeclareVectorInputPort("u", total);
  for (size_t i = 0; i < sizes_.size(); ++i) {
    const int offset = offsets_[i];
    const int size = sizes_[i];
    DeclareVectorOutputPort("y" + std::to_string(i), size,
                            [this, offset, size](const Context& context, Eigen::VectorXd* y) {
                              *y = get_input_port(0).Eval(context).segment(offset, size);
                            });
  }
}

}  // namespace spinner::systems
