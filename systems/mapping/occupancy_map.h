#pragma once
/// @file
/// OccupancyMap: the onboard 3D occupancy map -- a log-odds grid in the world
/// frame W over a rolling window centred on the vehicle, with free space from
/// ray traversal, inflation for the planner, and distance queries.
///
/// ## Grid and window
/// @code
///   voxel key  k = floor(p_W / resolution_m)   (int per axis; voxel k = [k res, (k+1) res))
///   window     n_i = round(window_size_m[i] / resolution_m) voxels per axis
///              keys o_i <= k_i < o_i + n_i,  o = floor(center / res) - floor(n / 2)
///   storage    slot(k) = ((k_x mod n_x) n_y + (k_y mod n_y)) n_z + (k_z mod n_z)
/// @endcode
/// The storage is a ring buffer in key space: a key keeps its slot while it is in
/// the window, so Recenter moves no data. It clears the voxels that leave the
/// window to unknown (log-odds 0) and computes the inflation counters of those
/// that enter. Memory is fixed by the window at construction (memory_bytes()):
/// per voxel a float log-odds, a uint16 inflation counter, two frame flag bits (miss,
/// hit) and a bit "at log_odds_min" (6.4 B; 12.8 MB at the defaults, 200 x 200 x 50
/// voxels). Nothing grows.
///
/// ## InsertFrame: the discretized OctoMap-style update
/// @code
///   pass 1, per point p (in order):
///     d = p - o;  if |d| > max_ray_length_m: end = o + d max/|d|, no hit
///                 else if key(p) is outside the window: end = p, no hit
///                 else: hit at key(p); with discretize_endpoints, end = centre of key(p), and
///                       the ray is skipped if key(p) already has a hit this frame; else end = p
///     for each voxel of SegmentTraversal(o, end) inside the window: flag |= kMiss
///   pass 2, per voxel with a flag (a scan of the flag bits, 64 a word, in slot order), but
///   those with only a miss already at log_odds_min (no change; their bit skips them):
///     L += (flag & kHit) ? log_odds_hit : log_odds_miss;  L = clamp(L, min, max);  flag = 0
///     if the voxel's occupied state flipped: +-1 on the inflation counter of every voxel
///       whose centre is within inflation_radius_m of its centre (a precomputed offset list)
/// @endcode
/// discretize_endpoints is OctoMap's discretized insertion (insertPointCloud with
/// discretize): one ray per distinct endpoint voxel, to its centre. Close to the
/// sensor a voxel of a surface holds many returns, so a frame traces fewer rays and
/// crosses fewer voxels (bench_occupancy_map counts both); the free space is that of
/// rays ending within half a voxel of the true returns.
/// So within one frame every voxel gets at most one update, and a hit wins over
/// any number of misses through the same voxel (a ray grazing a surface another
/// ray hit does not erase it, and many rays through a voxel near the sensor count
/// once). The free space of a ray includes its own endpoint voxel, which its hit
/// then overrides. A segment that leaves the window stops there; an origin outside
/// the window starts at the segment's entry into it. Cost: O(voxels crossed) per
/// ray, an inline DDA (voxel_traversal.h), plus O(voxels in the window / 64) for the
/// scan and O(inflation offsets) per occupancy flip; no allocation.
///
/// ## Recenter
/// The voxels that leave are cleared (the occupied ones withdraw their inflation); those that
/// enter start unknown, their counters stamped by the occupied voxels of the band within the
/// inflation's reach of them. Cost O(voxels leaving + voxels of that band + occupied ones x
/// inflation offsets): a shift by one voxel in x moves a slab of n_y n_z voxels; a jump
/// farther than the window clears everything (O(voxels)).
///
/// ## States
/// occupied: L >= occupied_threshold;  free: L <= free_threshold;  unknown: in
/// between, never observed (L = 0), or outside the window.
///
/// ## Queries
/// - At(p): the state of key(p). O(1).
/// - IsOccupiedInflated(p): some occupied voxel's centre lies within
///   inflation_radius_m of the centre of key(p) (voxel centre to voxel centre).
///   O(1): a per-voxel counter of such occupied voxels in the window, kept by
///   InsertFrame and Recenter. Outside the window: false.
/// - DistanceToNearestOccupied(p, max): the exact Euclidean distance from p to the
///   nearest occupied voxel centre in the window, or max if none is within max.
///   Searches Chebyshev shells of keys around key(p), r = 0, 1, ..., and stops once
///   (r - 1/2) res (a lower bound for every centre in shell r) reaches the best
///   distance or max: O((min(distance, max) / res)^3) voxel reads.
///
/// Not thread-safe for InsertFrame or Recenter concurrent with anything; the
/// queries are const and may run concurrently with each other.

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/mapping/voxel_traversal.h"

namespace spinner::systems::mapping {

struct OccupancyMapParams {
  /// Voxel side. Must be > 0.
  double resolution_m = 0.2;
  /// Extent of the rolling window (x, y, z), each >= resolution_m; at most 2^31
  /// voxels in all.
  std::array<double, 3> window_size_m{{40.0, 40.0, 10.0}};
  /// Log-odds added per frame to a voxel with a hit (> 0) or only misses (< 0).
  double log_odds_hit = 0.85;
  double log_odds_miss = -0.4;
  /// Clamp of the log-odds: log_odds_min <= free_threshold < 0 < occupied_threshold
  /// <= log_odds_max, so that an unobserved voxel (0) is unknown and saturation
  /// keeps a voxel responsive to change.
  double log_odds_min = -2.0;
  double log_odds_max = 3.5;
  /// Occupied at L >= 0.7 (p ~ 0.67); free at L <= -0.2 (p ~ 0.45).
  double occupied_threshold = 0.7;
  double free_threshold = -0.2;
  /// Returns farther than this (> 0) insert free space up to it and no hit.
  double max_ray_length_m = 40.0;
  /// One ray per distinct endpoint voxel, to its centre (OctoMap's discretized
  /// insertion); false: every return's own ray.
  bool discretize_endpoints = true;
  /// Vehicle radius plus margin (>= 0; at most 30 resolutions).
  double inflation_radius_m = 0.25 + 0.1;
};

class OccupancyMap {
 public:
  enum class State : std::uint8_t { kUnknown, kFree, kOccupied };

  /// The window starts centred on the origin of W. Throws std::invalid_argument
  /// naming the parameter if one is out of range.
  explicit OccupancyMap(const OccupancyMapParams& params = OccupancyMapParams());

  /// Inserts one frame of points in W, seen from sensor_origin_W. A non-finite
  /// origin or point throws std::invalid_argument naming it (and its index), before
  /// anything is changed; so does an origin beyond +-2^30 resolutions.
  void InsertFrame(const Eigen::Vector3d& sensor_origin_W, const std::vector<Eigen::Vector3f>& points_W);

  /// Moves the window so that center_W's voxel is its centre voxel; voxels that
  /// leave are cleared to unknown. A no-op on the data if the window's keys stay.
  void Recenter(const Eigen::Vector3d& center_W);

  State At(const Eigen::Vector3d& p_W) const;
  bool IsOccupiedInflated(const Eigen::Vector3d& p_W) const;
  /// The same two queries by key (a planner's search works on keys): outside the window
  /// unknown, and not inflated-occupied.
  State At(const VoxelKey& k) const {
    if (!InWindow(k)) return State::kUnknown;
    const float L = log_odds_[Slot(k)];
    return L >= occupied_threshold_f_ ? State::kOccupied : (L <= free_threshold_f_ ? State::kFree : State::kUnknown);
  }
  bool IsOccupiedInflated(const VoxelKey& k) const { return InWindow(k) && inflation_[Slot(k)] > 0; }
  double DistanceToNearestOccupied(const Eigen::Vector3d& p_W, double max_distance_m) const;

  /// Log-odds of key(p) (0 outside the window), for tests and diagnostics.
  float LogOdds(const Eigen::Vector3d& p_W) const;

  const OccupancyMapParams& params() const { return params_; }
  /// Voxels per axis, and the window's first key (o above).
  const std::array<int, 3>& window_voxels() const { return n_; }
  const VoxelKey& window_origin() const { return origin_; }
  /// Whether key k is in the window.
  bool InWindow(const VoxelKey& k) const {
    return static_cast<unsigned>(k.x - origin_.x) < static_cast<unsigned>(n_[0]) &&
           static_cast<unsigned>(k.y - origin_.y) < static_cast<unsigned>(n_[1]) &&
           static_cast<unsigned>(k.z - origin_.z) < static_cast<unsigned>(n_[2]);
  }
  /// The centre of voxel k in W.
  Eigen::Vector3d CenterOf(const VoxelKey& k) const;
  /// Every occupied voxel in the window (for tests and display; allocates).
  std::vector<VoxelKey> OccupiedVoxels() const;

  /// Incremented by every InsertFrame and Recenter.
  std::uint64_t version() const { return version_; }
  /// Bytes held by the grid's arrays (fixed at construction).
  std::size_t memory_bytes() const;

 private:
  struct Offset {
    int dx, dy, dz;
  };
  // The slot of an in-window key, through the per-axis tables (kept by Recenter).
  std::uint32_t Slot(const VoxelKey& k) const {
    return slot_x_[k.x - origin_.x] + slot_y_[k.y - origin_.y] + slot_z_[k.z - origin_.z];
  }
  bool KeyInWindow(const Eigen::Vector3d& p, VoxelKey* k) const;
  VoxelKey KeyOfSlot(std::size_t s) const;
  bool IsOccupiedValue(float L) const { return L >= occupied_threshold_f_; }
  // end_inside: key(end) is in the window (then no voxel of the segment needs a check).
  void InsertRay(const Eigen::Vector3d& origin, bool origin_inside, const Eigen::Vector3d& end, bool end_inside);
  void AddInflation(const VoxelKey& k, int delta);
  void SetOrigin(const VoxelKey& origin);

  OccupancyMapParams params_;
  float occupied_threshold_f_;
  float free_threshold_f_;
  std::array<int, 3> n_;
  VoxelKey origin_;
  std::vector<std::uint32_t> slot_x_, slot_y_, slot_z_;
  std::vector<float> log_odds_;
  std::vector<std::uint16_t> inflation_;
  std::vector<std::uint64_t> miss_bits_, hit_bits_;  // the frame's flags, a bit per slot
  std::vector<std::uint64_t> at_min_bits_;           // L == log_odds_min, a bit per slot
  std::vector<Offset> inflation_offsets_;
  int inflation_reach_ = 0;  // the offsets' largest |d| per axis, voxels
  std::uint64_t version_ = 0;
};

}  // namespace spinner::systems::mapping
