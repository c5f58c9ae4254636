#pragma once
/// @file
/// The voxels a segment passes through, by brute force and independently of the
/// DDA: candidates are the voxels around dense samples of the segment, and each is
/// kept iff an exact slab test on its half-open box [k res, (k+1) res) finds a t
/// in [0, 1] with a + t (b - a) inside it.

#include <cmath>
#include <set>
#include <tuple>

#include <Eigen/Core>

namespace spinner::systems::mapping::testing {

using Key = std::tuple<int, int, int>;

// An interval of t with open or closed ends.
struct Interval {
  double lo, hi;
  bool lo_closed, hi_closed;
};

inline bool Intersect(Interval* acc, const Interval& v) {
  if (v.lo > acc->lo || (v.lo == acc->lo && !v.lo_closed)) {
    acc->lo_closed = v.lo == acc->lo ? (acc->lo_closed && v.lo_closed) : v.lo_closed;
    acc->lo = v.lo;
  }
  if (v.hi < acc->hi || (v.hi == acc->hi && !v.hi_closed)) {
    acc->hi_closed = v.hi == acc->hi ? (acc->hi_closed && v.hi_closed) : v.hi_closed;
    acc->hi = v.hi;
  }
  return acc->lo < acc->hi || (acc->lo == acc->hi && acc->lo_closed && acc->hi_closed);
}

/// Whether the segment a -> b meets voxel k's half-open box.
inline bool SegmentMeetsVoxel(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double res, const Key& k) {
  const int key[3] = {std::get<0>(k), std::get<1>(k), std::get<2>(k)};
  Interval acc{0.0, 1.0, true, true};
  for (int i = 0; i < 3; ++i) {
    const double lo = key[i] * res, hi = (key[i] + 1) * res, d = b[i] - a[i];
    if (d == 0) {
      if (!(lo <= a[i] && a[i] < hi)) return false;
      continue;
    }
    const Interval v = d > 0 ? Interval{(lo - a[i]) / d, (hi - a[i]) / d, true, false}
                             : Interval{(hi - a[i]) / d, (lo - a[i]) / d, false, true};
    if (!Intersect(&acc, v)) return false;
  }
  return true;
}

/// Every voxel the segment a -> b meets.
inline std::set<Key> BruteForceSegmentVoxels(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double res) {
  std::set<Key> candidates;
  const int samples = 2 + static_cast<int>(std::ceil(4.0 * (b - a).norm() / res));
  for (int j = 0; j <= samples; ++j) {
    const Eigen::Vector3d p = a + (b - a) * (static_cast<double>(j) / samples);
    const int x = static_cast<int>(std::floor(p.x() / res)), y = static_cast<int>(std::floor(p.y() / res)),
              z = static_cast<int>(std::floor(p.z() / res));
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) candidates.emplace(x + dx, y + dy, z + dz);
  }
  std::set<Key> out;
  for (const Key& k : candidates) {
    if (SegmentMeetsVoxel(a, b, res, k)) out.insert(k);
  }
  return out;
}

}  // namespace spinner::systems::mapping::testing
