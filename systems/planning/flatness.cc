#include "spinner/systems/planning/flatness.h"

#include <cmath>

namespace spinner::systems::planning {

Eigen::Vector3d CalcYawAveragedDrag(const vehicle::VehicleModel& model) {
  const double dxy = 0.5 * (model.drag_kg_s.x() + model.drag_kg_s.y());
  return Eigen::Vector3d(dxy, dxy, model.drag_kg_s.z());
}

Eigen::Quaterniond CalcTiltQuaternion(const Eigen::Vector3d& z_b) {
  const double w = 1.0 + z_b.z();
  const double n2 = w * w + z_b.x() * z_b.x() + z_b.y() * z_b.y();
  if (!(n2 > 1e-24)) return Eigen::Quaterniond(0.0, 1.0, 0.0, 0.0);  // z_b = -e_z: half turn about x
  const double inv = 1.0 / std::sqrt(n2);
  return Eigen::Quaterniond(w * inv, -z_b.y() * inv, z_b.x() * inv, 0.0);
}

ReferencePoint CalcReferencePoint(const FlatOutput& flat, const vehicle::VehicleModel& model,
                                  double t) {
  ReferencePoint ref;
  ref.time_s = t;
  ref.position = flat.position;
  ref.velocity = flat.velocity;
  ref.acceleration = flat.acceleration;
  const Eigen::Vector3d d = CalcYawAveragedDrag(model);
  const Eigen::Vector3d f = model.mass_kg * (flat.acceleration + model.gravity_m_s2 * Eigen::Vector3d::UnitZ()) +
                            d.cwiseProduct(flat.velocity);
  const double thrust = f.norm();
  ref.collective_thrust_n = thrust;
  if (!(thrust >= kFreeFallThrustN)) {  // free fall (or a non-finite input): upright and still
    return ref;                         // attitude identity, axis e_z, rates 0 (the defaults)
  }
  const Eigen::Vector3d z_b = f / thrust;
  const Eigen::Vector3d fdot = model.mass_kg * flat.jerk + d.cwiseProduct(flat.acceleration);
  const Eigen::Vector3d z_dot = (fdot - z_b * z_b.dot(fdot)) / thrust;
  ref.thrust_axis = z_b;
  ref.thrust_axis_rate = z_dot;
  ref.attitude = CalcTiltQuaternion(z_b);
  const Eigen::Matrix3d r = ref.attitude.toRotationMatrix();
  const Eigen::Vector3d w_perp = z_b.cross(z_dot);
  ref.body_rates = Eigen::Vector3d(r.col(0).dot(w_perp), r.col(1).dot(w_perp), 0.0);
  return ref;
}

}  // namespace spinner::systems::planning
