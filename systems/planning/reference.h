#pragma once
/// @file
/// What the flight controller tracks: a full-state reference point obtained from a
/// trajectory's flat outputs by differential flatness, and a horizon of them at the NMPC's
/// stage times.
///
/// The vehicle spins freely about z_B, so a reference has no yaw: its attitude is the tilt
/// alone, the smallest rotation taking z_W to the desired thrust axis z_b,ref (a quaternion
/// with zero z component), and its angular reference is the world-frame rate of that axis,
/// dz_b,ref/dt, which does not depend on yaw either. See flatness.h for the formulas.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace spinner::systems::planning {

struct ReferencePoint {
  double time_s = 0.0;
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< p_ref, m, W
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< v_ref, m/s, W
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< a_ref, m/s^2, W
  /// Yaw-free tilt: the smallest rotation from z_W to z_b,ref (z component 0).
  Eigen::Quaterniond attitude = Eigen::Quaterniond::Identity();
  Eigen::Vector3d thrust_axis = Eigen::Vector3d::UnitZ();       ///< z_b,ref, W, unit
  Eigen::Vector3d thrust_axis_rate = Eigen::Vector3d::Zero();   ///< dz_b,ref/dt, 1/s, W
  /// Body rates of the yaw-free reference frame (x, y; z = 0), rad/s. Informative: the
  /// controller tracks thrust_axis_rate, which is the same thing without the yaw.
  Eigen::Vector3d body_rates = Eigen::Vector3d::Zero();
  double collective_thrust_n = 0.0;  ///< T_ref = sum of the rotor thrusts, N
};

/// Reference points at t0 + k dt, k = 0..N (N + 1 points), filled in place by a source.
struct ReferenceHorizon {
  double dt_s = 0.0;
  std::vector<ReferencePoint> points;
};

}  // namespace spinner::systems::planning
