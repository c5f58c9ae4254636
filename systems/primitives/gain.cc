#include "spinner/systems/primitives/gain.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {

Gain::Gain(const Eigen::MatrixXd& D) : D_(D) {
  if (D.rows() == 0 || D.cols() == 0) {
    throw std::invalid_argument("Gain: the matrix D is empty (" + std::to_string(D.rows()) + " x " +
                                std::to_string(D.cols()) + "); give a matrix of at least 1 x 1");
  }
  for (Eigen::Index r = 0; r < D.rows(); ++r) {
    for (Eigen::Index c = 0; c < D.cols(); ++c) {
      if (!std::isfinite(D(r, c))) {
        throw std::invalid_argument("Gain: D(" + std::to_string(r) + ", " + std::to_string(c) +
                                    ") = " + internal::FormatDouble(D(r, c)) + " is not finite");
      }
    }
  }
  DeclareVectorInputPort("u", static_cast<int>(D.cols()));
  DeclareVectorOutputPort("y", static_cast<int>(D.rows()), &Gain::CalcOutput);
}

Gain::Gain(double k, int n) : k_(k), scalar_(true) {
  internal::ThrowUnlessPositiveSize("Gain(k, n)", "the size n", n);
  if (!std::isfinite(k)) {
    throw std::invalid_argument("Gain(k, n): k = " + internal::FormatDouble(k) + " is not finite");
  }
  D_ = k * Eigen::MatrixXd::Identity(n, n);
  DeclareVectorInputPort("u", n);
  DeclareVectorOutputPort("y", n, &Gain::CalcOutput);
}

void Gain::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& u = get_input_port(0).Eval(context);
  if (scalar_) {
    *y = k_ * u;
  } else {
    y->noalias() = D_ * u;
  }
}

}  // namespace spinner::systems
