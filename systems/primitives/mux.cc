#include "spinner/systems/primitives/mux.h"

#include <stdexcept>
#include <string>
#include <utility>

namespace spinner::systems {

Mux::Mux(std::vector<int> input_sizes) : sizes_(std::move(input_sizes)) {
  if (sizes_.empty()) {
    throw std::invalid_argument("Mux: it has zero inputs; give at least one input size");
  }
  int total = 0;
  for (size_t i = 0; i < sizes_.size(); ++i) {
    if (sizes_[i] < 0) {
      throw std::invalid_argument("Mux: the size of input u" + std::to_string(i) +
                                  " is negative (" + std::to_string(sizes_[i]) + ")");
    }
    offsets_.push_back(total);
    total += sizes_[i];
  }
  for (size_t i = 0; i < sizes_.size(); ++i) {
    DeclareVectorInputPort("u" + std::to_string(i), sizes_[i]);
  }
  DeclareVectorOutputPort("y", total, &Mux::CalcOutput);
}

void Mux::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  for (size_t i = 0; i < sizes_.size(); ++i) {
    y->segment(offsets_[i], sizes_[i]) = get_input_port(static_cast<int>(i)).Eval(context);
  }
}

}  // namespace spinner::systems
