#pragma once
/// @file
/// VoxelDownsampler: one point per leaf cube of a LiDAR frame, the frame-level downsampling
/// an iterated Kalman update works on (FAST-LIO2 filters each scan to 0.3-0.5 m before
/// matching it to the map).
///
/// Points with a range (distance from the sensor origin) outside [min_range_m, max_range_m]
/// are dropped first (the airframe, and returns too far to trust). The rest are binned in
/// cubes of side leaf_size_m; each occupied cube gives the point of the frame nearest its
/// centre -- a measured point, not a centroid, so a plane's points stay on the plane. Output
/// order is by cube key (deterministic). O(n log n) by sorting (key, index) pairs in a buffer
/// that is reused: after the first frame of a given size nothing is allocated.

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/sensors/point_cloud.h"

namespace spinner::systems::estimators {

class VoxelDownsampler {
 public:
  /// Throws std::invalid_argument naming the parameter unless 0 < leaf_size_m,
  /// 0 <= min_range_m < max_range_m, all finite, and max_range_m / leaf_size_m < 2^20.
  VoxelDownsampler(double leaf_size_m, double min_range_m, double max_range_m);

  double leaf_size_m() const { return leaf_; }

  /// Writes one point per occupied cube of `cloud` (sensor frame, m) to `out` (cleared first).
  void Downsample(const PointCloud& cloud, std::vector<Eigen::Vector3f>* out);

 private:
  double leaf_, min_range_, max_range_;
  std::vector<std::pair<std::uint64_t, int>> keys_;
};

}  // namespace spinner::systems::estimators
