#pragma once
/// @file
/// Differential flatness of the translational model: from a trajectory's flat outputs
/// (position and its derivatives) to the full reference the NMPC tracks.
///
/// The model is the paper's Eq. 2, m a = T z_b - R D R^T v + m g (g = -|g| e_z, W), with
/// the body drag D = diag(D_x, D_y, D_z): m, |g| and D of the vehicle::VehicleModel given. Because the vehicle spins about z_b (5-15 rad/s),
/// R = R_tilt R_z(psi(t)) with psi sweeping through 2 pi every fraction of a second, and
/// over one spin period
/// @code
///   mean_psi R_z(psi) D R_z(psi)^T = diag((D_x + D_y) / 2, (D_x + D_y) / 2, D_z) =: D_avg.
/// @endcode
/// This is exact on average over a spin at zero tilt; at tilt phi the averaged world drag is
/// R_tilt D_avg R_tilt^T, which differs from D_avg by O(phi^2 |D_z - D_xy|) (the paper's
/// drag is nearly isotropic, so this is well below the model's own uncertainty). Spinner
/// uses D_avg in W, which keeps the map yaw-free and explicit:
/// @code
///   f      = m (a + g e_z) + D_avg v          the thrust vector, N, W (so that T z_b = f, Eq. 2)
///   T      = |f|                              collective thrust
///   z_b    = f / |f|                          thrust axis
///   fdot   = m jerk + D_avg a
///   dz_b/dt = (I - z_b z_b^T) fdot / |f|      the thrust axis's rate (world frame)
/// @endcode
/// Attitude: the yaw-free tilt q, the smallest rotation from e_z to z_b,
/// @code
///   q = normalize([1 + z_b,z ;  -z_b,y ;  z_b,x ;  0])     (w, x, y, z; its z component is 0)
/// @endcode
/// and for z_b = -e_z (upside down, where the smallest rotation is not unique) the half turn
/// about x, q = [0; 1; 0; 0]. Body rates: those of the frame R(q) in its own axes, x and y,
///   omega_x = x_b . (z_b x dz_b/dt),  omega_y = y_b . (z_b x dz_b/dt),  omega_z = 0:
/// the tilt-only frame does have a yaw rate of its own, but the vehicle's yaw is free and
/// no controller tracks it, so it is reported as 0 (reference.h).
///
/// Free fall. When |f| < kFreeFallThrustN (the trajectory asks for no thrust, e.g. a = -g
/// e_z at rest) the axis is undefined and its rate is unbounded. Then T = |f| (the small
/// value, not clamped), z_b = e_z, q = identity, dz_b/dt = 0 and body rates 0: an upright,
/// still reference with (next to) no thrust, never NaN. Above the threshold the formulas
/// hold unchanged (large but finite rates close to it).
///
/// Snap is not used: the angular acceleration reference would need it, but the NMPC derives
/// its own from its model.

#include "spinner/systems/planning/reference.h"
#include "spinner/systems/planning/trajectory.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::systems::planning {

/// |f| below which the reference is the free-fall one of the file comment, N.
inline constexpr double kFreeFallThrustN = 1e-9;

/// diag((D_x + D_y) / 2, (D_x + D_y) / 2, D_z), as its diagonal.
Eigen::Vector3d CalcYawAveragedDrag(const vehicle::VehicleModel& model);

/// The reference at time t (stored in time_s) for the flat outputs `flat`. Does not
/// validate `model` (call vehicle::ValidateVehicleModel once) and does not allocate.
ReferencePoint CalcReferencePoint(const FlatOutput& flat, const vehicle::VehicleModel& model,
                                  double t);

/// The yaw-free tilt quaternion taking e_z to the unit vector z_b (file comment).
Eigen::Quaterniond CalcTiltQuaternion(const Eigen::Vector3d& z_b);

}  // namespace spinner::systems::planning
