#include "spinner/systems/primitives/pass_through.h"

#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {

PassThrough::PassThrough(int n) : size_(n) {
  internal::ThrowUnlessPositiveSize("PassThrough", "the size n", n);
  DeclareVectorInputPort("u", n);
  DeclareVectorOutputPort("y", n, &PassThrough::CalcOutput);
}

void PassThrough::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  *y = get_input_port(0).Eval(context);
}

}  // namespace spinner::systems
