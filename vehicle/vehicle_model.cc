#include "spinner/vehicle/vehicle_model.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/LU>

namespace spinner::vehicle {

namespace {

[[noreturn]] void Bad(const char* type, const char* field, const std::string& rule, double value) {
  std::ostringstream os;
  os << type << ": " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(os.str());
}

void Positive(const char* field, double v) {
  if (!(std::isfinite(v) && v > 0.0)) Bad("VehicleModel", field, "finite and positive", v);
}

void NonNegative(const char* field, double v) {
  if (!(std::isfinite(v) && v >= 0.0)) Bad("VehicleModel", field, "finite and >= 0", v);
}

void Scale(const char* field, double v) {
  if (!(std::isfinite(v) && v >= kMinModelScale && v <= kMaxModelScale)) {
    std::ostringstream rule;
    rule << "a finite scale factor in [" << kMinModelScale << ", " << kMaxModelScale << "]";
    Bad("VehicleModelError", field, rule.str(), v);
  }
}

}  // namespace

Eigen::Matrix<double, 4, 3> VehicleModel::CalcFullAllocationMatrix() const {
  Eigen::Matrix<double, 4, 3> m;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d& r = rotor_xy_m[static_cast<size_t>(i)];
    m.col(i) << 1.0, r.y(), -r.x(), -spin[i] * torque_coeff_m;
  }
  return m;
}

Eigen::Matrix3d VehicleModel::CalcAllocationMatrix() const {
  return CalcFullAllocationMatrix().topRows<3>();
}

Eigen::Matrix3d VehicleModel::CalcAllocationInverse() const {
  return CalcAllocationMatrix().inverse();
}

Eigen::Vector3d VehicleModel::CalcCollectiveSplit() const { return CalcAllocationInverse().col(0); }

Eigen::Vector3d VehicleModel::CalcHoverThrusts() const {
  return CalcAllocationMatrix().partialPivLu().solve(
      Eigen::Vector3d(mass_kg * gravity_m_s2, 0.0, 0.0));
}

Eigen::Vector3d VehicleModel::CalcRpmForThrusts(const Eigen::Vector3d& thrust_n) const {
  Eigen::Vector3d rpm;
  for (int i = 0; i < 3; ++i) {
    const double u = thrust_n[i];
    const double w = std::isfinite(u) ? std::sqrt(std::max(u, 0.0) / thrust_coeff_n_per_rpm2)
                                      : min_rpm;
    rpm[i] = std::clamp(w, min_rpm, max_rpm);
  }
  return rpm;
}

void ValidateVehicleModel(const VehicleModel& m) {
  Positive("mass_kg", m.mass_kg);
  NonNegative("gravity_m_s2", m.gravity_m_s2);
  for (int i = 0; i < 3; ++i) {
    Positive("inertia_kg_m2", m.inertia_kg_m2[i]);
    NonNegative("drag_kg_s", m.drag_kg_s[i]);
    const Eigen::Vector2d& r = m.rotor_xy_m[static_cast<size_t>(i)];
    if (!r.allFinite()) Bad("VehicleModel", "rotor_xy_m", "finite", r.norm());
    if (m.spin[i] != 1.0 && m.spin[i] != -1.0) Bad("VehicleModel", "spin", "+1 or -1", m.spin[i]);
  }
  Positive("thrust_coeff_n_per_rpm2", m.thrust_coeff_n_per_rpm2);
  Positive("torque_coeff_m", m.torque_coeff_m);
  NonNegative("min_rpm", m.min_rpm);
  Positive("max_rpm", m.max_rpm);
  if (!(m.min_rpm < m.max_rpm)) Bad("VehicleModel", "min_rpm", "below max_rpm", m.min_rpm);
  Positive("motor_time_constant_s", m.motor_time_constant_s);
  const double det = m.CalcAllocationMatrix().determinant();
  if (!(std::abs(det) > 1e-6))
    Bad("VehicleModel", "rotor_xy_m", "non-collinear (allocation det != 0)", det);
  const Eigen::Vector3d c = m.CalcCollectiveSplit();
  if (!(c.minCoeff() > 0.0)) {
    Bad("VehicleModel", "rotor_xy_m",
        "around the centre of mass (M^-1 [1;0;0] > 0); smallest share", c.minCoeff());
  }
  const double hover_rpm = std::sqrt(m.CalcHoverThrusts().maxCoeff() / m.thrust_coeff_n_per_rpm2);
  if (!(hover_rpm < m.max_rpm)) {
    std::ostringstream rule;
    rule << "above the hover speed " << hover_rpm << " rpm (m g with k_t)";
    Bad("VehicleModel", "max_rpm", rule.str(), m.max_rpm);
  }
}

void ValidateVehicleModelError(const VehicleModelError& e) {
  Scale("mass", e.mass);
  Scale("inertia", e.inertia);
  Scale("drag", e.drag);
  Scale("thrust_coeff", e.thrust_coeff);
  Scale("torque_coeff", e.torque_coeff);
  Scale("motor_time_constant", e.motor_time_constant);
  if (!e.com_offset_m.allFinite())
    Bad("VehicleModelError", "com_offset_m", "finite", e.com_offset_m.norm());
}

VehicleModel ApplyModelError(const VehicleModel& nominal, const VehicleModelError& e) {
  ValidateVehicleModelError(e);
  double nearest_hub = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& r : nominal.rotor_xy_m) nearest_hub = std::min(nearest_hub, r.norm());
  if (!(e.com_offset_m.norm() < nearest_hub)) {
    std::ostringstream rule;
    rule << "shorter than the nearest hub's distance from the centre of mass (" << nearest_hub
         << " m)";
    Bad("VehicleModelError", "com_offset_m", rule.str(), e.com_offset_m.norm());
  }
  VehicleModel m = nominal;
  m.mass_kg *= e.mass;
  m.inertia_kg_m2 *= e.inertia;
  m.drag_kg_s *= e.drag;
  m.thrust_coeff_n_per_rpm2 *= e.thrust_coeff;
  m.torque_coeff_m *= e.torque_coeff;
  m.motor_time_constant_s *= e.motor_time_constant;
  for (Eigen::Vector2d& r : m.rotor_xy_m) r -= e.com_offset_m.head<2>();
  return m;
}

}  // namespace spinner::vehicle
