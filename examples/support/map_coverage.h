#pragma once
/// @file
/// MapCoverage: how much of the true obstacle surface near a flown route the onboard map
/// caught (the campaign's "map coverage", examples/support/campaign.h: the spinning tilted
/// LiDAR against the de-spun one).
///
/// Definition, on the map's own voxels (keys systems::mapping::KeyOf at its resolution res,
/// centres OccupancyMap::CenterOf):
/// @code
///   corridor   keys whose centre c lies, for some point p of the path (the polyline through
///              its samples, taken every res along its length, step 2 below), within
///              corridor_radius_m of p horizontally (|c_xy - p_xy| <= R) and within band_m
///              of it vertically (|c_z - p_z| <= band_m)
///   surface    a corridor key whose centre is nearer than s to the scene's triangles
///              (SceneClearance::Distance(c, s) < s), s = surface_distance_m, by default
///              (0) half the voxel's diagonal, res sqrt(3) / 2: a surface through the voxel
///              passes within s of its centre
///   caught     a surface key that was occupied in the map (or, with count_neighbours, one
///              of its 26 neighbours was: a return lands in the voxel beside the one whose
///              centre is nearest the surface) at some Observe while it was in the window
///   fraction   caught / surface (0 with no surface key)
/// @endcode
/// A key is counted once it has been in the corridor of an Observe's samples while inside the
/// map's window; keys of the corridor outside the window are left for a later call. The map
/// is a rolling window that forgets what falls behind the vehicle, so what was caught stays
/// caught.
///
/// Observe(map, path_since_last), per call:
/// @code
///   1. every surface key seen before and not yet caught: if in the window and caught now,
///      it is caught
///   2. the path (the previous call's last sample, then path_since_last) resampled along its
///      length at most res apart; each sample's cylinder of keys marked in a box of flags (a
///      byte a key) over the samples' bounds, in chunks of samples at most 8 m across, so each
///      key is visited once a chunk
///   3. per marked key in the window, not yet decided (a hash set of decided keys): one truth
///      query (SceneClearance::Distance with max s) and, for a surface key, the map's
///      occupancy of its 3 x 3 x 3 block
/// @endcode
/// The resampling: the union of the samples' discs misses at most R - sqrt(R^2 - res^2 / 4)
/// of the swept corridor's half-width (1.7 mm at R = 3 m, res = 0.2 m). Cost per call:
/// O(samples R^2 band / res^3) marks, one hash look-up per distinct key of the call's
/// corridor, one truth query per new key, 27 map reads per new or pending surface key.
/// Memory: the decided keys (~10^5 on a 50 m route with R = 3 m) and the pending surface keys.
/// Measured (Release, a shared 2-core machine): the garage's 63 m oracle route on the LIO and
/// the onboard map, an Observe per second of flight: 98 calls, median 1.0 ms, mean 1.35 ms,
/// max 13.6 ms (132 ms in all against 84 s of wall time); 101,870 keys decided, 5,148 surface.

#include <cstddef>
#include <cstdint>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>

#include "examples/support/scene_clearance.h"
#include "spinner/physics/scene.h"
#include "spinner/systems/mapping/occupancy_map.h"

namespace spinner::examples {

struct MapCoverageParams {
  /// Horizontal distance from the flown path (> 0).
  double corridor_radius_m = 3.0;
  /// Vertical half-height of the corridor about the path (>= 0).
  double band_m = 1.0;
  /// A voxel is on the true surface if its centre is nearer than this to the scene's triangles
  /// (> 0), or 0: half the map's voxel diagonal, resolution sqrt(3) / 2.
  double surface_distance_m = 0.0;
  /// A surface voxel counts as caught if it or one of its 26 neighbours is occupied (false:
  /// the voxel itself).
  bool count_neighbours = true;
};

class MapCoverage {
 public:
  /// Builds the scene's SceneClearance (keeps a reference to `scene`, which must outlive
  /// this). Throws std::invalid_argument naming the parameter out of range, or if the scene is
  /// not committed.
  explicit MapCoverage(const physics::Scene& scene, const MapCoverageParams& params = MapCoverageParams());

  /// Accumulates the coverage of `map` along the samples flown since the last call (see the
  /// file comment). Throws std::invalid_argument if a sample is not finite or beyond 2^29
  /// resolutions, or if `map`'s resolution differs from the first call's (the keys would
  /// not be the same voxels), before anything changes.
  void Observe(const systems::mapping::OccupancyMap& map, const std::vector<Eigen::Vector3d>& path_since_last);

  /// caught_voxels / surface_voxels, 0 with none.
  double fraction() const;
  long long surface_voxels() const { return surface_; }
  long long caught_voxels() const { return caught_; }
  /// Keys decided so far (surface or not).
  long long decided_voxels() const { return static_cast<long long>(decided_.size()); }
  /// The surface distance in use (the default is known from the first Observe; 0 before).
  double surface_distance_m() const { return surface_distance_m_; }
  const MapCoverageParams& params() const { return params_; }

 private:
  struct KeyHash {
    std::size_t operator()(const systems::mapping::VoxelKey& k) const {
      return static_cast<std::size_t>(static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.x)) * 73856093ull ^
                                      static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.y)) * 19349669ull ^
                                      static_cast<std::uint64_t>(static_cast<std::uint32_t>(k.z)) * 83492791ull);
    }
  };
  bool Caught(const systems::mapping::OccupancyMap& map, const systems::mapping::VoxelKey& k) const;
  void VisitChunk(const systems::mapping::OccupancyMap& map, const std::vector<Eigen::Vector3d>& samples);

  MapCoverageParams params_;
  SceneClearance clearance_;
  double resolution_m_ = 0.0, surface_distance_m_ = 0.0;
  bool has_last_ = false;
  Eigen::Vector3d last_ = Eigen::Vector3d::Zero();
  std::unordered_set<systems::mapping::VoxelKey, KeyHash> decided_;
  std::vector<systems::mapping::VoxelKey> pending_;  // surface keys not yet caught
  std::vector<std::uint8_t> marks_;                   // the box of flags (scratch)
  long long surface_ = 0, caught_ = 0;
};

}  // namespace spinner::examples
