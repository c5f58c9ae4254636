#include "spinner/systems/primitives/zero_order_hold.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {

ZeroOrderHold::ZeroOrderHold(double period, int size, double offset)
    : period_(period), offset_(offset), size_(size) {
  if (!(std::isfinite(period) && period > 0.0)) {
    throw std::invalid_argument("ZeroOrderHold: the period must be positive and finite, got " +
                                internal::FormatDouble(period) + " s");
  }
  if (!(std::isfinite(offset) && offset >= 0.0)) {
    throw std::invalid_argument("ZeroOrderHold: the offset must be >= 0 and finite, got " +
                                internal::FormatDouble(offset) + " s");
  }
  internal::ThrowUnlessPositiveSize("ZeroOrderHold", "the size", size);
  DeclareDiscreteState(size);
  DeclareVectorInputPort("u", size);
  DeclareVectorOutputPort("y", size, &ZeroOrderHold::CalcOutput, OutputDependence::kStateOnly);
  DeclarePeriodicDiscreteUpdateEvent(period, offset, &ZeroOrderHold::Sample);
}

void ZeroOrderHold::set_initial_value(Context* context, const Eigen::VectorXd& x) const {
  ValidateContext(*context);
  const std::string where = "ZeroOrderHold::set_initial_value on system '" + GetPathName() + "'";
  if (x.size() != size_) {
    throw std::invalid_argument(where + ": the hold has size " + std::to_string(size_) +
                                ", got a vector of size " + std::to_string(x.size()));
  }
  internal::ThrowUnlessFinite(where, "x", x);
  context->get_mutable_discrete_state(0) = x;
}

void ZeroOrderHold::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0);
}

void ZeroOrderHold::Sample(const Context& context, DiscreteValues* next) const {
  next->get_mutable_vector(0) = get_input_port(0).Eval(context);
}

}  // namespace spinner::systems
