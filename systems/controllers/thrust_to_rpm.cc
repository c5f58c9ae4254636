#include "spinner/systems/controllers/thrust_to_rpm.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinner::systems {

ThrustToRpm::ThrustToRpm(double thrust_coeff_n_per_rpm2, double min_rpm, double max_rpm)
    : k_t_(thrust_coeff_n_per_rpm2), min_rpm_(min_rpm), max_rpm_(max_rpm) {
  if (!(k_t_ > 0.0) || !std::isfinite(k_t_) || !(min_rpm_ >= 0.0) || !(max_rpm_ > min_rpm_) ||
      !std::isfinite(max_rpm_)) {
    std::ostringstream os;
    os << "ThrustToRpm: need k_t > 0 and 0 <= min_rpm < max_rpm, got k_t " << k_t_
       << ", min_rpm " << min_rpm_ << ", max_rpm " << max_rpm_;
    throw std::invalid_argument(os.str());
  }
  DeclareVectorInputPort("thrusts", 3);
  DeclareVectorOutputPort("rpm_cmd", 3, &ThrustToRpm::CalcRpm);
}

void ThrustToRpm::CalcRpm(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& u = get_thrusts_input_port().Eval(context);
  for (int i = 0; i < 3; ++i) {
    const double rpm = std::isfinite(u[i]) ? std::sqrt(std::max(u[i], 0.0) / k_t_) : min_rpm_;
    (*y)[i] = std::clamp(rpm, min_rpm_, max_rpm_);
  }
}

}  // namespace spinner::systems
