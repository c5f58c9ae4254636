#include "spinner/systems/primitives/integrator_block.h"

#include <stdexcept>
#include <string>

#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {
namespace {

int CheckedSize(int n) {
  internal::ThrowUnlessPositiveSize("IntegratorBlock", "the size n", n);
  return n;
}

}  // namespace

IntegratorBlock::IntegratorBlock(int n) : IntegratorBlock(Eigen::VectorXd::Zero(CheckedSize(n))) {}

IntegratorBlock::IntegratorBlock(const Eigen::VectorXd& initial)
    : size_(static_cast<int>(initial.size())) {
  internal::ThrowUnlessPositiveSize("IntegratorBlock", "the size of the initial value", size_);
  internal::ThrowUnlessFinite("IntegratorBlock", "initial value", initial);
  DeclareContinuousState(initial, 0, 0, size_);
  DeclareVectorInputPort("u", size_);
  DeclareVectorOutputPort("y", size_, &IntegratorBlock::CalcOutput, OutputDependence::kStateOnly);
}

void IntegratorBlock::set_initial_value(Context* context, const Eigen::VectorXd& x) const {
  ValidateContext(*context);
  const std::string where = "IntegratorBlock::set_initial_value on system '" + GetPathName() + "'";
  if (x.size() != size_) {
    throw std::invalid_argument(where + ": the block has " + std::to_string(size_) +
                                " states, got a vector of size " + std::to_string(x.size()));
  }
  internal::ThrowUnlessFinite(where, "x", x);
  context->get_mutable_continuous_state_vector() = x;
}

void IntegratorBlock::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_continuous_state_vector();
}

void IntegratorBlock::DoCalcTimeDerivatives(const Context& context,
                                            ContinuousState* derivatives) const {
  derivatives->get_mutable_vector() = get_input_port(0).Eval(context);
}

}  // namespace spinner::systems
