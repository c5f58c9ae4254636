// spinner-navigate: autonomous waypoint missions on LiDAR-inertial odometry (paper Sec. IV-C,
// IV-D). SPINNER flies a MINCO trajectory through sparse waypoints in a parking garage (the
// paper: 63 m in 125 s, > 1000 m^2, no external positioning) or a windy forest, with the full
// stack on its own estimate:
//
//   waypoints -> [MINCO] -> [TrajectorySource] -> [Nmpc] -> [Indi] --rpm_cmd--> [SpinnerPlant] <- [WindField]
//                                                   ^ state      ^ gyro, rpm        |
//                                [LidarInertialOdometry] <--imu-- [Mid-360 IMU] <---+
//                                         ^------points------ [Lidar in the scene] <+
//   (examples/support/simulated_flight.h, with the scene and Estimator::kLio)
// Nothing from the ground truth reaches the controller but the start pose, which defines the
// map's frame (as a real mission's first LiDAR frame does). Scenes (examples/support/
// mission.h): garage -- 40 x 30 m, pillars every 8 m; the route runs along the south aisle,
// crosses in the car-free strip at the east wall and comes back along the north aisle: 63 m at
// 1.4 m (the paper gives a path length, not a loop). forest -- 60 x 60 m, 0.1 trees/m^2; a route
// planned through the trunks from a clearing to a point ~50 m away, in wind and turbulence.
// results.json: path_length_m and duration_s (set by the waypoints and speed limits), and the
// flight's figures (SetFlightResults); goals are null where a shortened run cannot assess them.
// study = spin_rates: the garage mission at each plate width, under spin_rates.<mm>.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "examples/support/flight_config.h"
#include "examples/support/mission.h"
#include "examples/support/scene_clearance.h"
#include "examples/support/simulated_flight.h"
#include "examples/support/spinner_config.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/planning/minco_trajectory.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;

constexpr const char* kStudyYaml = R"(scene: garage                            # garage | forest
study: mission                           # mission | spin_rates (the garage at three plates)
mission:
  # The garage route (x, y, z triples, m): south aisle y = 7.5 between the pillar rows at
  # y = 5 and 10, the car-free strip at the east wall (x > 37.8), north aisle y = 22.5.
  garage_waypoints_m: [14.6, 7.5, 1.4,  22.0, 7.5, 1.4,  28.0, 7.5, 1.4,  34.0, 7.5, 1.4,
                       37.6, 7.6, 1.4,  38.9, 9.0, 1.4,  38.9, 15.0, 1.4,  38.9, 21.0, 1.4,
                       37.6, 22.4, 1.4,  34.0, 22.5, 1.4,  28.0, 22.5, 1.4,  22.0, 22.5, 1.4,
                       20.0, 22.5, 1.4,  13.5, 22.5, 1.4]
  forest_start_xy_m: [5.0, 30.0]
  forest_goal_xy_m: [55.0, 30.0]
  forest_altitude_m: 1.2                 # lower crowns start above ~1.8 m: higher, the route doubles (forest_route.h)
  forest_clearance_m: 0.9
  minco_order: 4                         # minimum snap
  max_velocity_m_s: 0.8
  max_acceleration_m_s2: 0.6
  hover_before_s: 2.0
  hover_after_s: 3.0
  waypoint_tolerance_m: 0.3
  max_time_s: 0.0                        # > 0: end the flight then (a short run, e.g. for CI)
  sample_period_s: 0.02
  integrator: rk4
  step_s: 0.001
  spin_rate_plates_mm: [20.0, 30.0, 40.0]
  paper:
    garage_path_m: 63.0
    garage_duration_s: 125.0
    spin_rates_rad_s: [15.2, 9.3, 5.4]
forest_wind:
  constant_m_s: [1.5, 0.5, 0.0]
  sigma_m_s: [0.6, 0.6, 0.3]
  length_scale_m: [30.0, 15.0, 5.0]
  convection_speed_m_s: 1.6
)";

// Missions fly on the LIO by default (--set estimator=state_sensor flies them on the state feed).
const study::StudySpec kSpec{
    "navigate",
    "Autonomous waypoint missions (paper Sec. IV-C/D): a MINCO trajectory through sparse waypoints in a parking "
    "garage (63 m) or a windy forest (~50 m), flown by NMPC + INDI on the vehicle's own LiDAR-inertial odometry; "
    "reports completion, clearance, ATE, drift, tracking error, LIO timing and the map. study=spin_rates: 3 plates.",
    std::string(physics::DefaultSpinnerYaml()) + kStudyYaml + examples::FlightConfigYaml("lio", false)};

struct NavigateConfig {
  examples::FlightParams flight;
  std::string scene, study;
  std::vector<double> garage_waypoints, plates_mm, paper_spins;
  Eigen::Matrix3Xd garage;  // the waypoints as columns
  Eigen::Vector2d forest_start = Eigen::Vector2d::Zero(), forest_goal = Eigen::Vector2d::Zero();
  examples::ForestRouteOptions route;
  systems::planning::MincoTrajectoryOptions minco;
  double hover_after_s = 0, tolerance_m = 0, max_time_s = 0, sample_s = 0, paper_path = 0, paper_duration = 0;
  examples::IntegratorChoice integrator;
  physics::WindFieldParams forest_wind;

  void Serialize(study::Archive* a) {
    flight.Serialize(a);
    a->Visit("scene", &scene, study::OneOf({"garage", "forest"}));
    a->Visit("study", &study, study::OneOf({"mission", "spin_rates"}));
    study::Archive m = a->Sub("mission");
    m.Visit("garage_waypoints_m", &garage_waypoints, Between(-1e4, 1e4), study::Groups(3, 2, 1000));
    garage = Eigen::Map<const Eigen::Matrix3Xd>(garage_waypoints.data(), 3, garage_waypoints.size() / 3);
    m.Visit("forest_start_xy_m", &forest_start, Between(-1e4, 1e4));
    m.Visit("forest_goal_xy_m", &forest_goal, Between(-1e4, 1e4));
    m.Visit("forest_altitude_m", &route.altitude_m, Positive(100.0));
    m.Visit("forest_clearance_m", &route.clearance_m, Positive(10.0));
    m.Visit("minco_order", &minco.order, Between(3, 4));
    m.Visit("max_velocity_m_s", &minco.time_allocation.max_velocity_m_s, Positive(50.0));
    m.Visit("max_acceleration_m_s2", &minco.time_allocation.max_acceleration_m_s2, Positive(50.0));
    m.Visit("hover_before_s", &minco.start_time_s, Positive(1e3));
    m.Visit("hover_after_s", &hover_after_s, Positive(1e3));
    m.Visit("waypoint_tolerance_m", &tolerance_m, Positive(10.0));
    m.Visit("max_time_s", &max_time_s, NonNegative(1e5));
    m.Visit("sample_period_s", &sample_s, Positive(1.0));
    integrator.Serialize(&m);  // integrator, step_s
    m.Require({"step_s", "sample_period_s"}, integrator.config.step <= sample_s, "step_s above sample_period_s");
    m.Visit("spin_rate_plates_mm", &plates_mm, Positive(200.0), study::Lengths(1, 20));
    m.Visit("paper.garage_path_m", &paper_path, Positive(1e4));
    m.Visit("paper.garage_duration_s", &paper_duration, Positive(1e5));
    m.Visit("paper.spin_rates_rad_s", &paper_spins, Positive(100.0), study::Lengths(0, 20));
    a->Visit("forest_wind.constant_m_s", &forest_wind.constant_m_s, Between(-50.0, 50.0));
    examples::VisitTurbulence(a, "forest_wind", false, &forest_wind.dryden);
  }
};

struct Mission {
  std::unique_ptr<examples::SimulatedFlight> flight;
  examples::MissionOutcome outcome{};
  examples::LioSummary lio{};
  // The onboard map (onboard_map.enabled), judged against the true scene: its occupied
  // voxels, and how many of their centres lie within 0.3 m of a true surface.
  double map_occupied = 0, map_on_surface = 0;
};

Mission Fly(const NavigateConfig& c, const examples::MissionWorld& world, const examples::FlightParams& flight,
            std::uint64_t seed, const std::string& label, const std::string& ply_path, bool progress) {
  const auto minco = std::shared_ptr(systems::planning::MakeMincoTrajectory(world.waypoints, c.minco));
  double end = minco->end_time() + c.hover_after_s;
  if (c.max_time_s > 0.0) end = std::min(end, c.max_time_s);
  examples::FlightSetup setup{flight, minco, world.waypoints.col(0), seed};
  setup.wind = world.wind;
  setup.scene = &world.scene;
  setup.integrator = c.integrator;
  setup.progress = {label, end, progress};
  Mission m{std::make_unique<examples::SimulatedFlight>(setup)};
  m.flight->FlySampled(end, c.sample_s);
  m.flight->Finish();
  m.outcome = examples::EvaluateMission(m.flight->trace(), *minco, world.waypoints, world.scene, c.tolerance_m);
  m.lio = m.flight->SummarizeLio(ply_path);
  if (const systems::mapping::OccupancyMap* map = m.flight->onboard_map()) {
    const examples::SceneClearance truth(world.scene);
    for (const systems::mapping::VoxelKey& k : map->OccupiedVoxels()) {
      ++m.map_occupied;
      m.map_on_surface += truth.Distance(map->CenterOf(k), 1.0) <= 0.3 ? 1 : 0;
    }
  }
  return m;
}

void SetFlightResults(study::Results* r, const std::string& prefix, const Mission& m, double nmpc_period_ms) {
  const examples::MissionOutcome& o = m.outcome;
  const examples::SimulatedFlight& f = *m.flight;
  r->Set(prefix + "path_length_m", o.path_length_m);
  r->Set(prefix + "duration_s", o.duration_s);
  r->Set(prefix + "truncated", o.truncated);
  r->Set(prefix + "mission_complete", o.complete);
  r->Set(prefix + "waypoints_passed", static_cast<long long>(o.waypoints_passed));
  r->Set(prefix + "waypoints", static_cast<long long>(o.waypoint_miss_m.size()));
  r->Set(prefix + "max_waypoint_miss_m", *std::max_element(o.waypoint_miss_m.begin(), o.waypoint_miss_m.end()));
  r->Set(prefix + "min_clearance_m", o.min_clearance_m);
  r->Set(prefix + "ate_rmse_m", o.ate_m);
  r->Set(prefix + "drift_pct", o.drift_pct);  // null without a path of 1 m
  r->Set(prefix + "end_point_error_m", o.end_point_error_m);
  r->Set(prefix + "max_tracking_error_m", o.max_tracking_error_m);
  study::SetPercentiles(r, prefix + "lio_ms", f.lio_frame_ms());  // null without the LIO
  r->Set(prefix + "lio_frames", m.lio.frames);
  r->Set(prefix + "lio_frames_skipped", m.lio.skipped);
  r->Set(prefix + "map_points", m.lio.map_points);
  r->Set(prefix + "map_bytes", m.lio.map_bytes);
  r->Set(prefix + "mean_yaw_rate_rad_s", f.trace().MeanYawRate());
  r->Set(prefix + "trim_yaw_rate_rad_s", f.trim_yaw_rate_rad_s());
  r->Set(prefix + "nmpc_failures", f.nmpc_failures());
  study::SetSolveTimeStats(r, prefix + "nmpc", f.nmpc().solve_ms, nmpc_period_ms);
  if (const systems::mapping::OccupancyMap* map = f.onboard_map()) {
    r->Set(prefix + "onboard_map.frames", static_cast<long long>(f.map_insert_ms().size()));
    r->Set(prefix + "onboard_map.occupied_voxels", m.map_occupied);
    // The judge's check (the true scene): the share of the occupied voxels within 0.3 m of a
    // true surface (half a voxel's diagonal at 0.2 m is 0.17 m).
    r->Set(prefix + "onboard_map.on_true_surface_fraction",
           m.map_occupied > 0 ? std::optional<double>(m.map_on_surface / m.map_occupied) : std::nullopt);
    r->Set(prefix + "onboard_map.memory_bytes", static_cast<long long>(map->memory_bytes()));
    study::SetPercentiles(r, prefix + "onboard_map.insert_ms", f.map_insert_ms());
  }
  r->Set(prefix + "wall_s", f.wall_s());
}

void Run(const study::StudyOptions& options, const NavigateConfig& c, study::Results* results) {
  const bool progress = !options.quiet();  // the flights' progress bars
  const double period_ms = 1e3 / c.flight.stack.nmpc.rate_hz;
  const auto wall0 = std::chrono::steady_clock::now();
  const std::string scene = c.study == "spin_rates" ? "garage" : c.scene;
  const examples::MissionWorld world =
      examples::MakeMissionWorld(scene, c.garage, c.forest_start, c.forest_goal, c.route, c.forest_wind);
  results->Set("scene", scene);
  results->Set("estimator", c.flight.estimator_name());

  if (c.study == "mission") {
    const Mission m = Fly(c, world, c.flight, options.seed(), c.scene, (options.out_dir() / "map.ply").string(),
                          progress);
    const examples::MissionOutcome& o = m.outcome;
    SetFlightResults(results, "", m, period_ms);
    // The goals are the whole mission's: a shortened run assesses none (null), nor a drift without its path.
    const auto goal = [&](const std::string& key, std::optional<bool> met) {
      results->Set("goals." + key, o.truncated ? std::nullopt : met);
    };
    if (c.scene == "garage") {
      results->Set("paper.path_length_m", c.paper_path);
      results->Set("paper.duration_s", c.paper_duration);
      goal("duration_within_paper", o.complete && o.duration_s <= c.paper_duration);
    }
    goal("mission_complete", o.complete);
    goal("clearance_above_0_2_m", o.min_clearance_m > 0.2);
    goal("ate_at_most_0_05_m", o.ate_m <= 0.05);
    goal("drift_at_most_0_5_pct", o.drift_pct ? std::optional(*o.drift_pct <= 0.5) : std::nullopt);
    examples::WriteMissionFiles(results, options.out_dir(), "", m.flight->trace(), o, m.lio.map);
    const std::vector<double>& lio = m.flight->lio_frame_ms();
    if (!options.quiet()) {
      std::printf("%s: %.1f m in %.1f s, complete %s, min clearance %.2f m, ATE %.4f m, drift %.3f %%, max tracking "
                  "%.3f m, LIO median %.2f ms p99 %.2f ms, map %.0f points (%.1f MB)\n", c.scene.c_str(),
                  o.path_length_m, o.duration_s, o.complete ? "yes" : "no", o.min_clearance_m, o.ate_m,
                  o.drift_pct.value_or(NAN), o.max_tracking_error_m.value_or(NAN), study::Percentile(lio, 0.5),
                  study::Percentile(lio, 0.99), m.lio.map_points, m.lio.map_bytes / 1e6);
    }
  } else {
    std::vector<double> ates, spins;
    for (size_t i = 0; i < c.plates_mm.size(); ++i) {
      physics::SpinnerParams vehicle = c.flight.vehicle;
      vehicle.plates_enabled = true;
      vehicle.plate.width_m = 1e-3 * c.plates_mm[i];
      const examples::FlightParams plate = c.flight.ForVehicle(vehicle, options.config());  // its spin, its model
      const std::string key = std::to_string(static_cast<int>(std::lround(c.plates_mm[i]))) + "mm";
      const Mission m = Fly(c, world, plate, options.seed(), "plates " + key,
                            (options.out_dir() / ("map_" + key + ".ply")).string(), progress);
      SetFlightResults(results, "spin_rates." + key + ".", m, period_ms);
      if (i < c.paper_spins.size()) results->Set("spin_rates." + key + ".paper_spin_rate_rad_s", c.paper_spins[i]);
      examples::WriteMissionFiles(results, options.out_dir(), "_" + key, m.flight->trace(), m.outcome, m.lio.map);
      ates.push_back(m.outcome.ate_m);
      spins.push_back(m.flight->trim_yaw_rate_rad_s());
      if (!options.quiet()) {
        std::printf("plates %s: spin %.2f rad/s, ATE %.4f m, drift %.3f %%, complete %s, clearance %.2f m\n",
                    key.c_str(), spins.back(), ates.back(), m.outcome.drift_pct.value_or(NAN),
                    m.outcome.complete ? "yes" : "no", m.outcome.min_clearance_m);
      }
    }
    results->Set("spin_rates.plates_mm", c.plates_mm);
    results->Set("spin_rates.spin_rate_rad_s", spins);
    results->Set("spin_rates.ate_rmse_m", ates);
  }
  results->Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
