#pragma once
/// @file
/// The vehicle's own arms and rotor discs as the Mid-360 sees them: the geometry of its self
/// returns, intersected analytically in the body frame B.
///
/// The sensor is rigidly mounted, so a ray's origin and direction in B do not depend on the
/// vehicle's motion: the self returns of a pulse are a function of the pattern and the mount
/// only (and of the blades' positions, drawn per ray). The model, for each hub c_i = (x_i, y_i,
/// z_i) in B:
/// @code
///   arm i:   a capsule of radius r_a about the segment (0, 0, z_i) -> c_i (the CoM axis to
///            the hub): a cylinder with a half sphere at each end
///   rotor i: the disc |p - c_i| <= R in the plane z = z_i; the blades cover the fraction f of
///            it (their solidity), so a ray that crosses the disc hits a blade if u_i < f,
///            u_i ~ U[0, 1) drawn per ray and rotor
///   range:   the smallest t > 0 of o_B + t d_B on any of them, or +inf
/// @endcode

#include <cstdint>
#include <limits>
#include <vector>

#include <Eigen/Core>

namespace spinner::systems {

struct LidarSelfReturnParams {
  bool enabled = false;
  std::vector<Eigen::Vector3d> hubs_B_m;  ///< rotor hub centres (the rotor planes' centres) in B, <= 8
  double rotor_radius_m = 0.0648;         ///< R: the propeller's radius (Gemfan 51477)
  double arm_radius_m = 0.008;            ///< r_a: assumed (a 16 mm carbon tube)
  double blade_fraction = 0.18;           ///< f: the disc's fraction covered by blades (solidity)
  double reflectivity = 0.1;              ///< assumed: black carbon and plastic
};

/// Throws std::invalid_argument naming the parameter (prefix "Lidar: parameter self_returns.")
/// if a radius is not positive, the fraction is outside [0, 1] or there are more than 8 hubs.
void ValidateLidarSelfReturnParams(const LidarSelfReturnParams& params);

/// The range along o_B + t d_B (d_B a unit vector) to the nearest self hit, or +inf.
/// `blade_uniforms` holds one U[0, 1) per hub.
double IntersectSelf(const LidarSelfReturnParams& params, const Eigen::Vector3d& o_B, const Eigen::Vector3d& d_B,
                     const double* blade_uniforms);

/// The range to the capsule of `radius` about the segment a -> b, or +inf (o outside it).
double IntersectSphere(const Eigen::Vector3d& centre, double radius, const Eigen::Vector3d& o,
                       const Eigen::Vector3d& d);
double IntersectArm(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const Eigen::Vector3d& o,
                    const Eigen::Vector3d& d);

}  // namespace spinner::systems
