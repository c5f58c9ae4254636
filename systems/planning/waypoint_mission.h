#pragma once
/// @file
/// WaypointMission: the sparse waypoints of a mission, handed to the planner one at a time.
///
/// @code
///                      +-----------------+
///   estimate [13] ---->| WaypointMission |--> goal [4]:   the current waypoint (x, y, z, W) and
///   (p first)          +-----------------+                1 if it is the last, else 0
///                                         --> status [3]: index of the current waypoint,
///                                                         waypoints, 1 once the last is reached
/// @endcode
/// A periodic update at update_rate_hz moves on to the next waypoint once the estimated
/// position is within acceptance_radius_m of the current one (the planner then turns towards
/// the next before it slows down for this one), and marks the mission reached once it is within
/// final_tolerance_m of the last. The mission is the vehicle's own: it reads the estimate,
/// never the truth. Before start_time_s the goal is NaN (the mission has not begun). Outputs
/// depend on state only.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems::planning {

struct WaypointMissionParams {
  Eigen::Matrix3Xd waypoints;          ///< the goals in order (the start excluded), >= 1
  double acceptance_radius_m = 1.5;    ///< > 0
  double final_tolerance_m = 0.3;      ///< > 0
  double update_rate_hz = 20.0;        ///< > 0
  double update_offset_s = 0.001;      ///< >= 0
  /// Before this time the goal is NaN (no goal: the planner holds the start), e.g. while the
  /// LIO and the map settle after take-off.
  double start_time_s = 0.0;
};

enum WaypointMissionStatusIndex { kMissionIndex = 0, kMissionWaypoints, kMissionReached, kMissionStatusSize };

class WaypointMission final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming the bad parameter (or the waypoint that is not finite).
  explicit WaypointMission(const WaypointMissionParams& params);

  const WaypointMissionParams& params() const { return params_; }
  const InputPort& get_estimate_input_port() const { return get_input_port(0); }
  const OutputPort& get_goal_output_port() const { return get_output_port(0); }
  const OutputPort& get_status_output_port() const { return get_output_port(1); }

 private:
  void Update(const Context& context, DiscreteValues* next) const;
  void CalcGoal(const Context& context, Eigen::VectorXd* y) const;
  void CalcStatus(const Context& context, Eigen::VectorXd* y) const;

  WaypointMissionParams params_;
};

}  // namespace spinner::systems::planning
