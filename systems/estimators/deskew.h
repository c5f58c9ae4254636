#pragma once
/// @file
/// De-skew: every point of a LiDAR frame moved into the LiDAR frame at the
/// frame's end (FAST-LIO2's convention), with the IMU poses across the frame.
///
/// A point p_L measured at t_i = frame_start_time_s + time_offset_s was taken
/// in L(t_i), the LiDAR frame at its own time. With the IMU poses X_WI(t_j) at
/// the samples across the frame (ImuIntegrator::poses()), the pose at t_i is
/// interpolated between the two samples around it (slerp in rotation, linear
/// in position: constant body rate and velocity within a sample interval,
/// exact in rotation for a constant spin), and with the mount X_IL:
/// @code
///   t_e    = frame_start_time_s + frame_duration_s                 (frame end)
///   X_WL(t) = X_WI(t) X_IL
///   p_Le   = X_WL(t_e)^-1 X_WL(t_i) p_L
///          = X_IL^-1 X_WI(t_e)^-1 X_WI(t_i) X_IL p_L
/// @endcode
/// The poses must span [t_first point, t_e] (std::out_of_range otherwise).
/// Points are walked in time order with a cursor into the poses (Livox frames
/// are in firing order; out-of-order points fall back to a binary search).
/// The output reuses its capacity: after the first frame, nothing is allocated.

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/estimators/imu_propagation.h"
#include "spinner/systems/sensors/point_cloud.h"

namespace spinner::systems::estimators {

class Deskewer {
 public:
  /// X_IL: the LiDAR frame L in the IMU frame I. Throws std::invalid_argument
  /// naming "X_IL" if it is not finite or its rotation is not orthonormal.
  explicit Deskewer(const Eigen::Isometry3d& X_IL);

  const Eigen::Isometry3d& X_IL() const { return X_IL_; }

  /// Writes `cloud`, every point moved into L at the frame's end, to `out`
  /// (the other fields copied; time offsets kept). `out` may be `&cloud`.
  void Deskew(const PointCloud& cloud, const std::vector<ImuPose>& poses, PointCloud* out) const;
  /// The same, into L at `target_time_s` instead of the frame's end (an estimator updates at an
  /// IMU sample's time, which need not be the frame's end); the poses must span it too.
  void Deskew(const PointCloud& cloud, const std::vector<ImuPose>& poses, double target_time_s,
              PointCloud* out) const;

 private:
  Eigen::Isometry3d X_IL_, X_LI_;
};

}  // namespace spinner::systems::estimators
