#include "spinner/physics/rotor_aero.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::physics {

namespace {

void CheckPositive(double value, const char* name) {
  if (!(std::isfinite(value) && value > 0.0)) {
    throw std::invalid_argument(std::string("RotorAeroParams: ") + name +
                                " must be finite and positive, got " + std::to_string(value));
  }
}

}  // namespace

void ValidateRotorAeroParams(const RotorAeroParams& p) {
  CheckPositive(p.radius_m, "radius_m");
  CheckPositive(p.solidity, "solidity");
  CheckPositive(p.lift_slope_per_rad, "lift_slope_per_rad");
  CheckPositive(p.profile_drag_coeff, "profile_drag_coeff");
  CheckPositive(p.air_density_kg_m3, "air_density_kg_m3");
  CheckPositive(p.thrust_coeff_n_s2, "thrust_coeff_n_s2");
}

RotorAero::RotorAero(const RotorAeroParams& params) : params_(params) {
  ValidateRotorAeroParams(params_);
  const double R = params_.radius_m;
  area_ = M_PI * R * R;
  ct0_ = params_.thrust_coeff_n_s2 / (params_.air_density_kg_m3 * area_ * R * R);
  lambda_h_ = std::sqrt(0.5 * ct0_);
  const double sa = params_.solidity * params_.lift_slope_per_rad;
  theta_ = 3.0 * (2.0 * ct0_ / sa + 0.5 * lambda_h_);
  k_h_ = params_.solidity * params_.air_density_kg_m3 * area_ * R *
         (params_.profile_drag_coeff + params_.lift_slope_per_rad * theta_ * lambda_h_) / 4.0;
}

double RotorAero::CalcThrustFactor(double mu) const {
  if (!(mu > 0.0)) return 1.0;
  const double half_sa = 0.5 * params_.solidity * params_.lift_slope_per_rad;
  const double blade = theta_ * (1.0 / 3.0 + 0.5 * mu * mu);
  // f(lambda) = 2 lambda sqrt(mu^2 + lambda^2) - C_T(lambda) = 0, C_T linear in lambda.
  double lambda = lambda_h_;
  for (int i = 0; i < 20; ++i) {
    const double s = std::sqrt(mu * mu + lambda * lambda);
    const double ct = half_sa * (blade - 0.5 * lambda);
    const double f = 2.0 * lambda * s - ct;
    const double df = 2.0 * s + 2.0 * lambda * lambda / s + 0.5 * half_sa;
    const double step = f / df;
    lambda -= step;
    if (std::abs(step) < 1e-15) break;
  }
  return half_sa * (blade - 0.5 * lambda) / ct0_;
}

double RotorAero::CalcInducedVelocity(double thrust_n) const {
  if (!(thrust_n > 0.0)) return 0.0;
  return std::sqrt(thrust_n / (2.0 * params_.air_density_kg_m3 * area_));
}

}  // namespace spinner::physics
