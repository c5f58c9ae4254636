#include "spinner/physics/mass_spring_damper.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::physics {

using systems::Context;
using systems::ContinuousState;

MassSpringDamper::MassSpringDamper(const MassSpringDamperParams& params) : params_(params) {
  auto require = [](bool ok, const std::string& what) {
    if (!ok) throw std::invalid_argument("MassSpringDamper: " + what);
  };
  require(std::isfinite(params.mass_kg) && params.mass_kg > 0,
          "mass_kg must be positive, got " + std::to_string(params.mass_kg));
  require(std::isfinite(params.stiffness_n_m) && params.stiffness_n_m >= 0,
          "stiffness_n_m must be >= 0, got " + std::to_string(params.stiffness_n_m));
  require(std::isfinite(params.damping_n_s_m) && params.damping_n_s_m >= 0,
          "damping_n_s_m must be >= 0, got " + std::to_string(params.damping_n_s_m));
  require(std::isfinite(params.x0_m) && std::isfinite(params.v0_m_s), "initial state must be finite");
  DeclareVectorInputPort("f", 1);
  DeclareContinuousState(Eigen::Vector2d(params.x0_m, params.v0_m_s), 1, 1, 0);
  DeclareVectorOutputPort("state", 2, &MassSpringDamper::CalcState,
                          systems::OutputDependence::kStateOnly);
}

double MassSpringDamper::natural_frequency_rad_s() const {
  return std::sqrt(params_.stiffness_n_m / params_.mass_kg);
}

double MassSpringDamper::damping_ratio() const {
  return params_.damping_n_s_m / (2.0 * std::sqrt(params_.stiffness_n_m * params_.mass_kg));
}

void MassSpringDamper::DoCalcTimeDerivatives(const Context& context,
                                             ContinuousState* derivatives) const {
  const ContinuousState& x = context.get_continuous_state();
  const double f = get_input_port(0).Eval(context)[0];
  const double pos = x[0];
  const double vel = x[1];
  (*derivatives)[0] = vel;
  (*derivatives)[1] = (f - params_.damping_n_s_m * vel - params_.stiffness_n_m * pos) / params_.mass_kg;
}

void MassSpringDamper::CalcState(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_continuous_state_vector();
}

Eigen::Vector2d MassSpringDamper::CalcFreeResponse(double t) const {
  const double m = params_.mass_kg, c = params_.damping_n_s_m, k = params_.stiffness_n_m;
  const double x0 = params_.x0_m, v0 = params_.v0_m_s;
  const double a = c / (2.0 * m);  // decay rate
  const double w0sq = k / m;
  const double disc = w0sq - a * a;
  const double e = std::exp(-a * t);
  if (disc > 1e-12 * std::max(1.0, w0sq)) {  // underdamped
    const double wd = std::sqrt(disc);
    const double A = x0, B = (v0 + a * x0) / wd;
    const double cs = std::cos(wd * t), sn = std::sin(wd * t);
    const double x = e * (A * cs + B * sn);
    const double v = e * ((-a * A + B * wd) * cs + (-a * B - A * wd) * sn);
    return {x, v};
  }
  if (disc < -1e-12 * std::max(1.0, w0sq)) {  // overdamped
    const double s = std::sqrt(-disc);
    const double r1 = -a + s, r2 = -a - s;
    const double C1 = (v0 - r2 * x0) / (r1 - r2), C2 = x0 - C1;
    return {C1 * std::exp(r1 * t) + C2 * std::exp(r2 * t),
            C1 * r1 * std::exp(r1 * t) + C2 * r2 * std::exp(r2 * t)};
  }
  // critically damped
  const double B = v0 + a * x0;
  return {e * (x0 + B * t), e * (B - a * (x0 + B * t))};
}

}  // namespace spinner::physics
