#include "spinner/physics/anti_torque_plate.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::physics {

namespace {

void Check(bool ok, const char* name, const char* rule, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("AntiTorquePlateParams: ") + name + " must be " +
                                rule + ", got " + std::to_string(value));
  }
}

}  // namespace

void ValidateAntiTorquePlateParams(const AntiTorquePlateParams& p) {
  Check(std::isfinite(p.width_m) && p.width_m > 0, "width_m", "finite and positive", p.width_m);
  Check(std::isfinite(p.length_m) && p.length_m > 0, "length_m", "finite and positive",
        p.length_m);
  Check(std::isfinite(p.depth_m) && p.depth_m >= 0, "depth_m", "finite and >= 0", p.depth_m);
  Check(std::isfinite(p.crossflow_drag_coeff) && p.crossflow_drag_coeff > 0,
        "crossflow_drag_coeff", "finite and positive", p.crossflow_drag_coeff);
  Check(std::isfinite(p.swirl_ratio) && p.swirl_ratio >= 0, "swirl_ratio", "finite and >= 0",
        p.swirl_ratio);
}

AntiTorquePlate::AntiTorquePlate(const AntiTorquePlateParams& params, double rho)
    : params_(params) {
  ValidateAntiTorquePlateParams(params_);
  if (!(std::isfinite(rho) && rho > 0)) {
    throw std::invalid_argument("AntiTorquePlate: air density must be finite and positive, got " +
                                std::to_string(rho));
  }
  half_q_coeff_ = 0.5 * rho * params_.crossflow_drag_coeff * 0.5 * area_m2();
}

PlateHalfForces AntiTorquePlate::CalcForces(double v_n, double v_t, double s) const {
  const double c_out = v_n + s * v_t;
  const double c_in = v_n - s * v_t;
  PlateHalfForces f;
  f.outer_n = half_q_coeff_ * std::abs(c_out) * c_out;
  f.inner_n = half_q_coeff_ * std::abs(c_in) * c_in;
  return f;
}

double AntiTorquePlate::CalcHoverYawDamping(double induced_m_s, double hub_radius_m) const {
  // F = 4 (1/2 rho C_D S/2) v_t v_n for |v_n| < v_t; v_n = r r_h; torque arm r_h.
  return 4.0 * half_q_coeff_ * params_.swirl_ratio * induced_m_s * hub_radius_m * hub_radius_m;
}

double AntiTorquePlate::CalcHoverRecovery(double induced_m_s) const {
  const double v_t = params_.swirl_ratio * induced_m_s;
  return 0.25 * params_.width_m * 2.0 * half_q_coeff_ * v_t * v_t;
}

}  // namespace spinner::physics
