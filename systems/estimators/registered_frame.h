#pragma once
/// @file
/// RegisteredFrame: one LiDAR frame as the LIO registered it -- every return de-skewed to the
/// frame's update time t_u and placed in the map's frame W by the estimate at t_u -- with the
/// sensor's origin at t_u. What a map built from the vehicle's own perception reads (the rays
/// from the origin to each point), and nothing of the ground truth.
///
/// The LIO block's `registered_frame` output is a RegisteredFrameHandle: a shared pointer to an
/// immutable frame, made once per processed frame, so reading it copies nothing.

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>

namespace spinner::systems::estimators {

struct RegisteredFrame {
  std::int64_t frame_index = -1;  ///< the PointCloud's frame_index
  double time_s = 0.0;            ///< t_u, the time the points are de-skewed to
  Eigen::Vector3d sensor_origin_W = Eigen::Vector3d::Zero();  ///< the LiDAR's origin at t_u
  std::vector<Eigen::Vector3f> points_W;                     ///< every return, in W
};

/// Null before the first processed frame.
using RegisteredFrameHandle = std::shared_ptr<const RegisteredFrame>;

}  // namespace spinner::systems::estimators
