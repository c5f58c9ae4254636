#pragma once
/// @file
/// PointCloud: one LiDAR frame, the value of the Lidar's abstract output port.
///
/// Points are in the sensor frame S (m, float, as a Livox packet carries
/// them), each with its own time offset from the frame's start: a point p_S
/// with offset dt was measured at t = frame_start_time_s + dt, from the pose
/// X_WS(t) the sensor had then. To put a point in the world, use that pose,
/// not the one at the frame's start or end (the difference is the motion
/// distortion an estimator must undo: 53 deg of yaw per frame at 9.3 rad/s).
/// Only returns are stored; `num_emitted` counts every pulse of the frame.

#include <cstdint>
#include <vector>

namespace spinner::systems {

struct LidarPoint {
  float x = 0.0f, y = 0.0f, z = 0.0f;  ///< m, sensor frame S
  float time_offset_s = 0.0f;          ///< since PointCloud::frame_start_time_s
  std::uint8_t reflectivity = 0;       ///< Livox scale: 0-150 diffuse 0-100 %
  std::uint8_t line = 0;               ///< laser (scan line) index, 0-3
  std::uint16_t tag = 0;               ///< reserved (Livox's tag byte), 0
};

struct PointCloud {
  std::int64_t frame_index = -1;     ///< k for the frame [k T, (k+1) T); -1: no frame yet
  double frame_start_time_s = 0.0;   ///< time of the frame's first pulse
  double frame_duration_s = 0.0;     ///< T
  std::int64_t num_emitted = 0;      ///< pulses fired in the frame (returns or not)
  std::vector<LidarPoint> points;    ///< the returns, in firing order
  /// How many of `points` are returns from the vehicle itself (the simulation's truth, for
  /// studies; a real sensor does not know, and an estimator must not read it).
  std::int64_t num_self_returns = 0;

  int size() const { return static_cast<int>(points.size()); }
  bool empty() const { return points.empty(); }
};

}  // namespace spinner::systems
