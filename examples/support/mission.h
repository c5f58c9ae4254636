#pragma once
/// @file
/// Waypoint missions (spinner-navigate): the world a mission flies in, and how a flight along
/// its trajectory went, judged from the flight's trace.
///
/// Worlds (physics/scene_generators.h): `garage` -- MakeGarage(default options) and the given
/// waypoints; `forest` -- MakeForest(default options, with a clearing of 3 m radius at the start)
/// and the route PlanForestRoute plans from the start to the goal (forest_route.h), in the
/// forest's wind.
///
/// Outcome, from the samples of a FlightTrace (true positions) and the trajectory:
///   path_length_m   the reference's length over the flown part of the trajectory
///                   [start, min(end of the flight, end of the trajectory)] (0.01 s steps);
///   duration_s      that part's duration (0 if the flight ends before the trajectory starts);
///   truncated       the flight ended before the trajectory did (a shortened run);
///   waypoint_miss_m each waypoint's closest approach; passed: within tolerance_m; complete: all;
///   clearance_m     the true position's distance to the scene's triangles (SceneClearance,
///                   up to 5 m), each sample, and its minimum;
///   ate_m, end_point_error_m   the estimate's RMS error and its error at the last sample;
///   max_tracking_error_m       max |p - p_ref| over the trajectory's time span -- none if no
///                   sample lies in it;
///   drift_pct       100 end_point_error / path_length -- none if the path is under 1 m, where
///                   the ratio measures the denominator more than the drift.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "examples/support/forest_route.h"
#include "examples/support/scene_clearance.h"
#include "examples/support/simulated_flight.h"
#include "spinner/physics/scene.h"
#include "spinner/physics/wind_field.h"
#include "spinner/study/results.h"
#include "spinner/systems/planning/trajectory.h"

namespace spinner::examples {

struct MissionWorld {
  physics::Scene scene;
  Eigen::Matrix3Xd waypoints;
  physics::WindFieldParams wind;  ///< still air in the garage
};

/// @throws std::invalid_argument for an unknown scene name; what PlanForestRoute throws.
MissionWorld MakeMissionWorld(const std::string& scene, const Eigen::Matrix3Xd& garage_waypoints,
                              const Eigen::Vector2d& forest_start, const Eigen::Vector2d& forest_goal,
                              const ForestRouteOptions& route, const physics::WindFieldParams& forest_wind);

struct MissionOutcome {
  double path_length_m = 0.0, duration_s = 0.0;
  bool truncated = false;
  std::vector<double> waypoint_miss_m;
  int waypoints_passed = 0;
  bool complete = false;
  std::vector<double> clearance_m;
  double min_clearance_m = 0.0;
  double ate_m = 0.0, end_point_error_m = 0.0;
  std::optional<double> max_tracking_error_m, drift_pct;
};

/// `truth`: the scene's exact distances (SceneClearance, built once per world).
MissionOutcome EvaluateMission(const FlightTrace& trace, const systems::planning::Trajectory& trajectory,
                               const Eigen::Matrix3Xd& waypoints, const SceneClearance& truth,
                               double tolerance_m);

/// A mission the vehicle planned itself (the onboard planner), judged from the trace alone:
/// there is no trajectory given in advance, so
///   reached         the true position came within tolerance_m of the last goal; reached_time_s
///                   the first sample where it did (or the trace's end)
///   path_length_m   the true path's length from the first sample to reached_time_s
///   duration_s      reached_time_s - the first sample's time
///   truncated       the flight ended without reaching it (the timeout)
///   waypoint_miss_m the closest approach to each goal; complete = reached
///   collision       min clearance (exact, SceneClearance) < vehicle_radius_m at any sample
///   max_tracking_error_m  over every sample; the rest as EvaluateMission.
struct PlannedMissionOutcome {
  MissionOutcome mission;
  bool reached = false, collision = false;
  double reached_time_s = 0.0;
};
PlannedMissionOutcome EvaluatePlannedMission(const FlightTrace& trace, const Eigen::Matrix3Xd& goals,
                                             const SceneClearance& truth, double tolerance_m,
                                             double vehicle_radius_m);

/// The flight's files and figures, `tag` in every name: trajectories<tag>.csv (t, the
/// reference, estimated and true positions, both errors, the clearance, the LIO's matched points
/// and residual, the yaw rate) with its figure estimation_error<tag>.png; top_view<tag>.csv, the
/// map's points within 0.8 m of the reference's median height (walls, pillars, cars, trunks; not the
/// floor and the ceiling, which would cover everything) under the three paths, with its figure
/// top_view<tag>.png.
void WriteMissionFiles(study::Results* results, const std::filesystem::path& dir, const std::string& tag,
                       const FlightTrace& trace, const MissionOutcome& outcome,
                       const std::vector<Eigen::Vector3f>& map);

}  // namespace spinner::examples
