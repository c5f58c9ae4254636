#include "spinner/physics/ground_contact.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::physics {

namespace {

void Check(bool ok, const char* name, const char* rule, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("GroundContactParams: ") + name + " must be " + rule +
                                ", got " + std::to_string(value));
  }
}

}  // namespace

void ValidateGroundContactParams(const GroundContactParams& p) {
  Check(std::isfinite(p.stiffness_n_m) && p.stiffness_n_m > 0, "stiffness_n_m",
        "finite and positive", p.stiffness_n_m);
  Check(std::isfinite(p.dissipation_s_m) && p.dissipation_s_m >= 0, "dissipation_s_m",
        "finite and >= 0", p.dissipation_s_m);
  Check(std::isfinite(p.friction_coeff) && p.friction_coeff >= 0, "friction_coeff",
        "finite and >= 0", p.friction_coeff);
  Check(std::isfinite(p.slip_speed_m_s) && p.slip_speed_m_s > 0, "slip_speed_m_s",
        "finite and positive", p.slip_speed_m_s);
}

Eigen::Vector3d CalcGroundContactForce(const GroundContactParams& p, const Eigen::Vector3d& p_W,
                                       const Eigen::Vector3d& v_W) {
  const double d = -p_W.z();
  if (!(d > 0.0)) return Eigen::Vector3d::Zero();
  const double normal = p.stiffness_n_m * d * (1.0 + p.dissipation_s_m * (-v_W.z()));
  if (!(normal > 0.0)) return Eigen::Vector3d::Zero();
  const Eigen::Vector2d v_t = v_W.head<2>();
  const double scale = -p.friction_coeff * normal /
                       std::sqrt(v_t.squaredNorm() + p.slip_speed_m_s * p.slip_speed_m_s);
  return Eigen::Vector3d(scale * v_t.x(), scale * v_t.y(), normal);
}

}  // namespace spinner::physics
