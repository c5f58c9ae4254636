#include "spinner/systems/primitives/constant.h"

#include <stdexcept>
#include <string>

#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {

Constant::Constant(const Eigen::VectorXd& value) : size_(static_cast<int>(value.size())) {
  if (value.size() == 0) {
    throw std::invalid_argument("Constant: the value is empty; give a vector of size >= 1");
  }
  internal::ThrowUnlessFinite("Constant", "value", value);
  DeclareNumericParameter(value);
  DeclareVectorOutputPort("y", size_, &Constant::CalcOutput, OutputDependence::kStateOnly);
}

const Eigen::VectorXd& Constant::get_value(const Context& context) const {
  ValidateContext(context);
  return context.get_numeric_parameter(0);
}

void Constant::set_value(Context* context, const Eigen::VectorXd& value) const {
  ValidateContext(*context);
  const std::string where = "Constant::set_value on system '" + GetPathName() + "'";
  if (value.size() != size_) {
    throw std::invalid_argument(where + ": the constant has size " + std::to_string(size_) +
                                ", got a vector of size " + std::to_string(value.size()));
  }
  internal::ThrowUnlessFinite(where, "value", value);
  context->get_mutable_numeric_parameter(0) = value;
}

void Constant::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_numeric_parameter(0);
}

}  // namespace spinner::systems
