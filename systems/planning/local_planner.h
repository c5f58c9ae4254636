#pragma once
/// @file
/// LocalPlanner: the receding-horizon planner -- plans on the vehicle's own occupancy map
/// towards the mission's current goal, and commits trajectories that the TrajectorySource
/// splices in without a jump.
///
/// @code
///                                +--------------+
///   map  (OccupancyMapHandle) -->|              |--> trajectory (TrajectoryHandle): the committed
///   goal [4] (WaypointMission) ->| LocalPlanner |      trajectory, a SplicedTrajectory
///                                |              |--> status [8] (LocalPlannerStatusIndex)
///                                +--------------+
/// @endcode
/// State: the committed trajectory (abstract state, starting as the constructor's, e.g. a
/// hover at the start) and the status counters (discrete). A periodic unrestricted update at
/// update_rate_hz (default 20 Hz) decides whether to plan:
///  - the map's version changed since the last check and the committed trajectory, from now to
///    its end, now crosses inflated occupancy (newly observed obstacles): plan now (counted as
///    a collision trigger);
///  - the goal changed;
///  - replan_period_s (0.1 s: >= 10 Hz) has passed since the last plan, unless the committed
///    trajectory already ends at the goal (then only the two triggers above plan again).
/// A plan takes effect latency_s after its trigger: t_s = t + latency_s (the modelled time of
/// the computation, so under the Simulator the reference does not change before a real
/// planner could have changed it). From the committed trajectory's p, v, a (, j) at t_s
/// (the head: the spliced reference is C^{s-1} at t_s):
///  1. local goal: the goal if within horizon_m, else the point horizon_m towards it; moved
///     back towards the start while it is inflated-occupied or outside the map's window;
///  2. front end: PathSearch (A* on the map; unknown space is free); a search that cannot
///     reach the local goal but ends at least min_progress_m from the start gives a partial
///     path to its nearest node;
///  3. back end: LocalTrajectoryOptimizer (MINCO, collision penalty, limits);
///  4. kOk: commit SplicedTrajectory::Splice(committed, the new MINCO from t_s, t_s, t).
/// When no plan is found (no path, or the back end fails), the failure is counted; if the
/// committed trajectory is in collision it commits the braking stop from the head
/// (MakeBrakingTrajectory, counted) -- otherwise the committed trajectory, which ends at rest
/// at a point that was free, stays -- and the next update retries.
///
/// Unknown space, deliberately: free for the search and the back end (an optimistic planner
/// flies into what it has not seen), made safe by re-checking the committed trajectory against
/// every new map and by every plan ending at rest: the vehicle never needs to see farther
/// than its stopping distance plus a replan. The goal's height band and the window limit
/// where a plan may go.
///
/// Every plan's wall time is in status (kPlannerLastMs) and in plan_ms(context) for a
/// flight's statistics.

#include <memory>
#include <vector>

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/mapping/onboard_map.h"
#include "spinner/systems/planning/local_trajectory.h"
#include "spinner/systems/planning/path_search.h"
#include "spinner/systems/planning/trajectory.h"

namespace spinner::systems::planning {

struct LocalPlannerParams {
  double update_rate_hz = 20.0;      ///< > 0
  double update_offset_s = 0.004;    ///< after the map's update at the same instant
  double replan_period_s = 0.1;      ///< > 0
  double latency_s = 0.05;           ///< >= 0, below 1 / update_rate_hz... any >= 0
  double horizon_m = 10.0;           ///< > 0, below search.max_range_m
  double min_progress_m = 1.0;       ///< a partial path must end this far from the start
  double brake_deceleration_m_s2 = 2.5;  ///< > 0
  PathSearchParams search;
  LocalTrajectoryParams trajectory;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

enum LocalPlannerStatusIndex {
  kPlannerPlans = 0,          ///< plans committed
  kPlannerFailures,           ///< plans attempted that found nothing
  kPlannerBrakes,             ///< braking stops committed
  kPlannerCollisionTriggers,  ///< plans triggered by new occupancy on the committed trajectory
  kPlannerLastMs,             ///< wall time of the last attempt, ms
  kPlannerAttempts,           ///< plans attempted
  kPlannerLastExpansions,     ///< A* expansions of the last attempt
  kPlannerLastSplice,         ///< t_s of the last commit, s (-1 before)
  kPlannerStatusSize
};

/// One plan, steps 1-3 of the file comment, without the block: from `head` (3 x order) towards
/// `goal` on `map`, with the caller's workspaces (reused across plans). ok: the back end's
/// MINCO (optimizer->minco(), local time from 0) is the plan.
struct LocalPlanResult {
  bool ok = false;
  bool partial = false;  ///< the search could not reach the local goal; the plan ends short
  PathSearch::Status search = PathSearch::Status::kNoPath;
  LocalTrajectoryOptimizer::Status trajectory = LocalTrajectoryOptimizer::Status::kCollision;
  int expansions = 0;
  Eigen::Vector3d local_goal = Eigen::Vector3d::Zero();
};
LocalPlanResult PlanTowards(const mapping::OccupancyMap& map, const Eigen::Ref<const Eigen::Matrix3Xd>& head,
                            const Eigen::Vector3d& goal, const LocalPlannerParams& params, PathSearch* search,
                            LocalTrajectoryOptimizer* optimizer);

class LocalPlanner final : public LeafSystem {
 public:
  /// `initial`: the committed trajectory until the first plan (e.g. a hover at the start).
  /// Throws std::invalid_argument for a null initial trajectory or a bad parameter.
  LocalPlanner(std::shared_ptr<const Trajectory> initial, const LocalPlannerParams& params = {});

  const LocalPlannerParams& params() const { return params_; }
  const InputPort& get_map_input_port() const { return get_input_port(0); }
  const InputPort& get_goal_input_port() const { return get_input_port(1); }
  const OutputPort& get_trajectory_output_port() const { return get_output_port(0); }
  const OutputPort& get_status_output_port() const { return get_output_port(1); }

  /// The wall time of every plan attempted in `context` (this system's), ms.
  const std::vector<double>& plan_ms(const Context& context) const;

  struct Workspace;  // .cc

 private:
  void Update(const Context& context, State* state) const;
  void CalcTrajectory(const Context& context, TrajectoryHandle* handle) const;
  void CalcStatus(const Context& context, Eigen::VectorXd* y) const;

  std::shared_ptr<const Trajectory> initial_;
  LocalPlannerParams params_;
  int workspace_ = -1;
};

}  // namespace spinner::systems::planning
