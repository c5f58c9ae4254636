#include "spinner/systems/primitives/saturation.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {
namespace {

Eigen::VectorXd Filled(double value, int n) {
  internal::ThrowUnlessPositiveSize("Saturation(min, max, n)", "the size n", n);
  return Eigen::VectorXd::Constant(n, value);
}

}  // namespace

Saturation::Saturation(double min, double max, int n)
    : Saturation(Filled(min, n), Filled(max, n)) {}

Saturation::Saturation(const Eigen::VectorXd& min, const Eigen::VectorXd& max)
    : min_(min), max_(max) {
  if (min.size() != max.size()) {
    throw std::invalid_argument("Saturation: min has size " + std::to_string(min.size()) +
                                " but max has size " + std::to_string(max.size()));
  }
  internal::ThrowUnlessPositiveSize("Saturation", "the size of the limits",
                                    static_cast<int>(min.size()));
  for (Eigen::Index i = 0; i < min.size(); ++i) {
    if (std::isnan(min[i]) || std::isnan(max[i])) {
      throw std::invalid_argument("Saturation: the limits at index " + std::to_string(i) +
                                  " are [" + internal::FormatDouble(min[i]) + ", " +
                                  internal::FormatDouble(max[i]) + "]; NaN is not a limit");
    }
    if (min[i] > max[i]) {
      throw std::invalid_argument("Saturation: min > max at index " + std::to_string(i) + " (" +
                                  internal::FormatDouble(min[i]) + " > " +
                                  internal::FormatDouble(max[i]) + ")");
    }
  }
  const int n = static_cast<int>(min.size());
  DeclareVectorInputPort("u", n);
  DeclareVectorOutputPort("y", n, &Saturation::CalcOutput);
}

void Saturation::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& u = get_input_port(0).Eval(context);
  for (Eigen::Index i = 0; i < u.size(); ++i) {
    const double ui = u[i];
    (*y)[i] = ui < min_[i] ? min_[i] : (ui > max_[i] ? max_[i] : ui);
  }
}

}  // namespace spinner::systems
