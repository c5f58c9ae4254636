#include "spinner/systems/primitives/adder.h"

#include <stdexcept>
#include <string>
#include <utility>

#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {

namespace {

std::vector<double> AllPlus(int num_inputs) {
  if (num_inputs < 1) {
    throw std::invalid_argument("Adder: the number of inputs must be >= 1, got " +
                                std::to_string(num_inputs));
  }
  return std::vector<double>(static_cast<size_t>(num_inputs), 1.0);
}

}  // namespace

Adder::Adder(int num_inputs, int size) : Adder(AllPlus(num_inputs), size) {}

Adder::Adder(std::vector<double> signs, int size) : signs_(std::move(signs)), size_(size) {
  if (signs_.empty()) {
    throw std::invalid_argument(
        "Adder: it has zero inputs; give num_inputs >= 1 (or one sign per input)");
  }
  for (size_t i = 0; i < signs_.size(); ++i) {
    if (signs_[i] != 1.0 && signs_[i] != -1.0) {
      throw std::invalid_argument("Adder: sign of input u" + std::to_string(i) + " is " +
                                  internal::FormatDouble(signs_[i]) + "; signs must be +1 or -1");
    }
  }
  internal::ThrowUnlessPositiveSize("Adder", "the input size", size);
  for (size_t i = 0; i < signs_.size(); ++i) {
    DeclareVectorInputPort("u" + std::to_string(i), size);
  }
  DeclareVectorOutputPort("y", size, &Adder::CalcOutput);
}

void Adder::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  y->setZero();
  for (size_t i = 0; i < signs_.size(); ++i) {
    const Eigen::VectorXd& u = get_input_port(static_cast<int>(i)).Eval(context);
    if (signs_[i] > 0.0) {
      *y += u;
    } else {
      *y -= u;
    }
  }
}

}  // namespace spinner::systems
