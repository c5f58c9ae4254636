#pragma once
/// @file
/// PathSearch: the receding-horizon planner's front end -- A* over the voxels of the onboard
/// occupancy map (systems/mapping/occupancy_map.h), from the plan's start to a local goal.
///
/// @code
///   nodes      the map's voxels in a box around the start: |k_x - s_x|, |k_y - s_y| <= R,
///              R = ceil(max_range_m / res), and z between the lower and the higher of start
///              and goal, widened by vertical_band_m each way; clipped to the map's window
///   blocked    IsOccupiedInflated(k): an occupied voxel's centre within the inflation radius
///              (the vehicle's radius plus a margin) -- except within start_escape_radius_m of
///              the start, so a start that newly observed occupancy inflates can still leave
///   free       everything else: unknown space counts as free (optimistic), because the
///              planner re-checks its committed trajectory against every new map version
///   moves      26-connected, cost = the distance between the voxel centres (res, res sqrt 2,
///              res sqrt 3), times 1 + clearance_cost if the voxel entered is near the
///              blocked space: one of the six voxels clearance_probe_m away along the axes is
///              blocked (a path keeps off the inflated boundary where there is room, so the
///              back end has slack around it, and squeezes along it only where it must)
///   heuristic  heuristic_weight x the Euclidean distance to the goal voxel's centre
///              (weight 1: A*, optimal; > 1: weighted A*, within that factor of optimal,
///              expanding far fewer nodes)
/// @endcode
/// The search stops at the goal's voxel (kFound), when the open list empties (kNoPath) or
/// after max_expansions (kBudget). For the last two, the expanded node nearest the goal is
/// reported, so a caller may take the partial path towards it.
///
/// Path: the start, the centres of the voxels between, the goal (just the two if they share
/// a voxel). ShortcutPath then keeps the start and the goal and drops every point that a
/// straight segment between its neighbours can skip: greedy line of sight, a segment free
/// if no voxel it passes through (SegmentTraversal) is blocked. Its `kept` gives the index of
/// every kept point in the input, which the back end uses to tell which part of the search
/// path each piece of its trajectory follows.
///
/// Workspace: the node arrays (cost, parent, a generation stamp so that nothing is cleared
/// between searches) and the heap grow to the largest box searched and are then reused: a
/// search of the same size allocates nothing but the output path.

#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/mapping/occupancy_map.h"

namespace spinner::systems::planning {

struct PathSearchParams {
  double max_range_m = 12.0;            ///< R in x and y around the start, > 0
  double vertical_band_m = 1.0;         ///< the z band's margin, >= 0
  double heuristic_weight = 1.5;        ///< >= 1
  int max_expansions = 60000;           ///< >= 1
  double start_escape_radius_m = 0.4;   ///< >= 0
  double clearance_cost = 1.0;          ///< >= 0
  double clearance_probe_m = 0.4;       ///< >= 0 (rounded to whole voxels; 0: no probe)
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

class PathSearch {
 public:
  enum class Status { kFound, kNoPath, kBudget, kStartOutside, kGoalOutside, kGoalBlocked };

  struct Result {
    Status status = Status::kNoPath;
    int expansions = 0;
    /// kFound: start .. goal; kNoPath / kBudget: start .. the expanded node nearest the goal
    /// (its centre); empty otherwise.
    std::vector<Eigen::Vector3d> path;
    /// The distance from the last path point to the goal (0 when found).
    double remaining_m = 0.0;
  };

  /// Throws std::invalid_argument naming the bad field of params.
  explicit PathSearch(const PathSearchParams& params = {});

  const PathSearchParams& params() const { return params_; }

  /// A* on `map` from start to goal (file comment). kStartOutside / kGoalOutside: the point is
  /// not in the search box (the goal must lie within max_range_m of the start in x and y, and
  /// both in the window); kGoalBlocked: the goal's voxel is blocked. Throws
  /// std::invalid_argument for a non-finite point.
  Result Search(const mapping::OccupancyMap& map, const Eigen::Vector3d& start, const Eigen::Vector3d& goal);

  /// Whether the straight segment a-b crosses no blocked voxel (blocked as in Search, with the
  /// escape radius around `start`).
  bool SegmentFree(const mapping::OccupancyMap& map, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                   const Eigen::Vector3d& start) const;

  /// Greedy line-of-sight shortcut of `path` (file comment): the kept points, in order, first
  /// and last included; *kept (if not null) their indices in `path`.
  std::vector<Eigen::Vector3d> ShortcutPath(const mapping::OccupancyMap& map, const std::vector<Eigen::Vector3d>& path,
                                            std::vector<int>* kept = nullptr) const;

  static const char* StatusName(Status status);

 private:
  bool Blocked(const mapping::OccupancyMap& map, const mapping::VoxelKey& k, const mapping::VoxelKey& start,
               int escape2) const;
  bool NearBlocked(const mapping::OccupancyMap& map, const mapping::VoxelKey& k, const mapping::VoxelKey& start,
                   int escape2, int probe) const;

  PathSearchParams params_;
  std::vector<float> g_;
  std::vector<std::int32_t> parent_;
  std::vector<std::uint32_t> stamp_;   // == generation_: g_ and parent_ valid
  std::vector<std::uint32_t> closed_;  // == generation_: expanded
  std::vector<std::pair<float, std::int32_t>> heap_;
  std::uint32_t generation_ = 0;
};

}  // namespace spinner::systems::planning
