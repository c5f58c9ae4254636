// spinner-navigate: autonomous missions on LiDAR-inertial odometry (paper Sec. IV-C, IV-D):
// "the UAV operates without external positioning systems or prior environmental maps. A set of
// sparse waypoints is provided, and the onboard trajectory planner computes smooth paths
// between them in real time". SPINNER flies a garage or a forest from a handful of sparse
// goals, with the full stack on its own estimate and its own map:
//
//   goals -> [WaypointMission] -> [LocalPlanner on the OnboardMap] -> [TrajectorySource] -> [Nmpc] -> [Indi] -> rpm
//                ^ estimate                ^ map <- [OnboardMap] <- registered frames <- [LIO] <- LiDAR, IMU
//   (examples/support/simulated_flight.h; diagrams/spinner/flight_stack.h with use_local_planner)
// Nothing of the scene reaches the vehicle but the start pose, which defines the map's frame (as
// a real mission's first LiDAR frame does). The judge alone reads the true scene: collisions
// (closer than the vehicle's radius, 0.19 m: hub 0.125 m + rotor 0.065 m) and min_clearance_m
// from exact distances to its triangles (SceneClearance).
//
// mission.planner = onboard (the default): the route, its length and duration are results of the
// flight. mission.planner = oracle, a labelled baseline: the route planned before take-off on the
// true scene (the garage's 14 hand-placed waypoints; the forest's PlanForestRoute through the
// true trunks) and flown as one MINCO, as the first wave did.
// Scenes (examples/support/mission_scene.h, scene.*): garage -- 40 x 30 m, pillars every 8 m,
// beams and pipes under the ceiling, optionally a blocked aisle; the sparse goals: start in the
// south aisle, the east strip, the end in the north aisle (the paper: 63 m in 125 s). forest --
// 60 x 60 m at scene.density_trees_per_m2, low branches, low crowns, leaning trunks, bushes; from
// a clearing at x = 5 m to a goal 50 m east, in wind and turbulence; the goals are moved to the
// nearest point 1 m clear of the true scene (the mission's designer may look; the vehicle never).
// results.json: reached, collision, duration_s, path_length_m, min_clearance_m, ATE, replans,
// braking stops, planner timing (plan_ms), map figures, the wall time and of it the replay's
// sampling (replay_wall_s); goals are null where a run cannot
// assess them. study = spin_rates: the garage mission at each plate width, under spin_rates.<mm>.
// study = campaign: examples/support/campaign.h.
#include <algorithm>
#include <cmath>
#include <chrono>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "examples/support/campaign.h"
#include "examples/support/flight_config.h"
#include "examples/support/mission.h"
#include "examples/support/mission_scene.h"
#include "examples/support/scene_clearance.h"
#include "examples/support/simulated_flight.h"
#include "examples/support/spinner_config.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/planning/minco_trajectory.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;

constexpr const char* kStudyYaml = R"(study: mission                           # mission | spin_rates (the garage at three plates) | campaign (examples/support/campaign.h)
mission:
  planner: onboard                       # onboard: the vehicle's own map and planner | oracle: a route on the true scene (baseline)
  # The garage's sparse goals (x, y, z triples, m): from the start in the south aisle (y = 7.5,
  # between the pillar rows at y = 5 and 10) to the car-free strip at the east wall (x > 37.8),
  # and the end in the north aisle (y = 22.5).
  garage_start_m: [14.6, 7.5, 1.4]
  garage_goals_m: [38.9, 15.0, 1.4,  13.5, 22.5, 1.4]
  # The oracle's garage route: 14 hand-placed waypoints along the same aisles (63 m at 1.4 m).
  garage_waypoints_m: [14.6, 7.5, 1.4,  22.0, 7.5, 1.4,  28.0, 7.5, 1.4,  34.0, 7.5, 1.4,
                       37.6, 7.6, 1.4,  38.9, 9.0, 1.4,  38.9, 15.0, 1.4,  38.9, 21.0, 1.4,
                       37.6, 22.4, 1.4,  34.0, 22.5, 1.4,  28.0, 22.5, 1.4,  22.0, 22.5, 1.4,
                       20.0, 22.5, 1.4,  13.5, 22.5, 1.4]
  forest_start_xy_m: [5.0, 30.0]
  forest_goals_xy_m: [55.0, 30.0]        # x, y pairs; the last is the end
  forest_altitude_m: 1.2                 # above the terrain
  goal_clearance_m: 1.0                  # forest goals move to the nearest point this clear of the true scene
  forest_clearance_m: 0.7                # the oracle's route: its inflation (vehicle 0.19 m + 0.5 m)
  goal_tolerance_m: 0.5                  # the judge: reached when the true position is this close to the last goal
  vehicle_radius_m: 0.19                 # the judge: a collision is any approach closer than this
  timeout_s: 200.0                       # onboard: the flight ends here if the goal is not reached
  hover_before_s: 2.0                    # at the start before the mission begins (the LIO and the map settle)
  hover_after_s: 3.0                     # oracle: after the trajectory's end
  minco_order: 4                         # oracle: minimum snap
  max_velocity_m_s: 0.8                  # oracle's time allocation
  max_acceleration_m_s2: 0.6
  waypoint_tolerance_m: 0.3              # oracle: a waypoint counts as passed this close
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

// Missions fly on the LIO by default (--set estimator=state_sensor flies the oracle's route on the state feed).
const study::StudySpec kSpec{
    "navigate",
    "Autonomous missions (paper Sec. IV-C/D) from sparse goals in a parking garage or a forest, with nothing of the "
    "scene given to the vehicle: its own LIO, occupancy map and receding-horizon planner (A* + MINCO), NMPC + INDI; "
    "reports reached, collisions, clearance, duration, path, ATE, replans and braking stops. mission.planner=oracle: "
    "the route planned on the true scene (baseline). study=spin_rates: the garage at 3 plates.",
    std::string(physics::DefaultSpinnerYaml()) + kStudyYaml + std::string(examples::SceneConfigYaml()) +
        examples::CampaignConfigYaml() + examples::FlightConfigYaml("lio", false)};

struct NavigateConfig {
  examples::FlightParams flight;
  examples::SceneConfig scene;
  examples::CampaignConfig campaign;
  std::string study, planner;
  std::vector<double> garage_waypoints, garage_goals, forest_goals, plates_mm, paper_spins;
  Eigen::Matrix3Xd garage;  // the oracle's waypoints as columns
  Eigen::Vector3d garage_start = Eigen::Vector3d::Zero();
  Eigen::Vector2d forest_start = Eigen::Vector2d::Zero();
  examples::ForestRouteOptions route;
  systems::planning::MincoTrajectoryOptions minco;
  double goal_clearance_m = 0, goal_tolerance_m = 0, vehicle_radius_m = 0, timeout_s = 0, hover_before_s = 0;
  double hover_after_s = 0, tolerance_m = 0, max_time_s = 0, sample_s = 0, paper_path = 0, paper_duration = 0;
  examples::IntegratorChoice integrator;
  physics::WindFieldParams forest_wind;

  bool onboard() const { return planner == "onboard"; }

  void Serialize(study::Archive* a) {
    flight.Serialize(a);
    scene.Serialize(a);
    campaign.Serialize(a);
    a->Visit("study", &study, study::OneOf({"mission", "spin_rates", "campaign"}));
    study::Archive m = a->Sub("mission");
    m.Visit("planner", &planner, study::OneOf({"onboard", "oracle"}));
    m.Require("planner", !onboard() || flight.lio(), "onboard needs estimator: lio (the map is built from the LIO's frames)");
    m.Visit("garage_start_m", &garage_start, Between(-1e4, 1e4));
    m.Visit("garage_goals_m", &garage_goals, Between(-1e4, 1e4), study::Groups(3, 1, 100));
    m.Visit("garage_waypoints_m", &garage_waypoints, Between(-1e4, 1e4), study::Groups(3, 2, 1000));
    garage = Eigen::Map<const Eigen::Matrix3Xd>(garage_waypoints.data(), 3, garage_waypoints.size() / 3);
    m.Visit("forest_start_xy_m", &forest_start, Between(-1e4, 1e4));
    m.Visit("forest_goals_xy_m", &forest_goals, Between(-1e4, 1e4), study::Groups(2, 1, 100));
    m.Visit("forest_altitude_m", &route.altitude_m, Positive(100.0));
    m.Visit("goal_clearance_m", &goal_clearance_m, NonNegative(10.0));
    m.Visit("forest_clearance_m", &route.clearance_m, Positive(10.0));
    m.Visit("goal_tolerance_m", &goal_tolerance_m, Positive(10.0));
    m.Visit("vehicle_radius_m", &vehicle_radius_m, Positive(5.0));
    m.Visit("timeout_s", &timeout_s, Positive(1e5));
    m.Visit("hover_before_s", &hover_before_s, NonNegative(1e3));
    minco.start_time_s = hover_before_s;
    m.Visit("minco_order", &minco.order, Between(3, 4));
    m.Visit("max_velocity_m_s", &minco.time_allocation.max_velocity_m_s, Positive(50.0));
    m.Visit("max_acceleration_m_s2", &minco.time_allocation.max_acceleration_m_s2, Positive(50.0));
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

// The world of a mission: the scene, the start, the goals (onboard) or the route (oracle).
struct World {
  examples::BuiltScene built;
  std::unique_ptr<examples::SceneClearance> truth;  // the judge's exact distances, built once
  Eigen::Vector3d start = Eigen::Vector3d::Zero();
  Eigen::Matrix3Xd goals;      // the sparse goals, the start excluded
  Eigen::Matrix3Xd waypoints;  // the oracle's route, the start included
  physics::WindFieldParams wind;
};

// The nearest point to `nominal` (xy spiral, 0.25 m steps, up to 10 m) at `altitude` above the
// terrain with `clearance` from the true scene: where the mission's designer puts a goal.
Eigen::Vector3d FreeGoal(const examples::SceneClearance& truth, const physics::ForestOptions& f,
                         const Eigen::Vector2d& nominal, double altitude, double clearance) {
  const auto at = [&](const Eigen::Vector2d& xy) {
    return Eigen::Vector3d(xy.x(), xy.y(), physics::ForestTerrainHeight(f, xy.x(), xy.y()) + altitude);
  };
  for (double r = 0.0; r <= 10.0; r += 0.25) {
    const int n = r == 0.0 ? 1 : static_cast<int>(std::ceil(2 * M_PI * r / 0.25));
    for (int k = 0; k < n; ++k) {
      const double a = 2 * M_PI * k / n;
      const Eigen::Vector3d p = at(nominal + r * Eigen::Vector2d(std::cos(a), std::sin(a)));
      if (truth.Distance(p, clearance + 0.01) >= clearance) return p;
    }
  }
  throw std::runtime_error("spinner-navigate: no point within 10 m of the goal (" + std::to_string(nominal.x()) +
                           ", " + std::to_string(nominal.y()) + ") is " + std::to_string(clearance) +
                           " m clear of the forest");
}

// On the heap, so that the scene never moves: the judge's SceneClearance keeps its address.
std::unique_ptr<const World> MakeWorld(const NavigateConfig& c, const std::string& scene_name) {
  auto world = std::make_unique<World>();
  World& w = *world;
  examples::SceneConfig scene = c.scene;
  scene.name = scene_name;
  w.built = examples::BuildScene(scene, c.forest_start);
  w.truth = std::make_unique<examples::SceneClearance>(w.built.scene);
  if (scene_name == "garage") {
    w.start = c.garage_start;
    w.goals = Eigen::Map<const Eigen::Matrix3Xd>(c.garage_goals.data(), 3, c.garage_goals.size() / 3);
    w.waypoints = c.garage;
  } else {
    const physics::ForestOptions& f = w.built.forest;
    w.start = Eigen::Vector3d(c.forest_start.x(), c.forest_start.y(),
                              physics::ForestTerrainHeight(f, c.forest_start.x(), c.forest_start.y()) +
                                  c.route.altitude_m);
    const examples::SceneClearance& truth = *w.truth;
    const int n = static_cast<int>(c.forest_goals.size() / 2);
    w.goals.resize(3, n);
    for (int i = 0; i < n; ++i) {
      w.goals.col(i) = FreeGoal(truth, f, Eigen::Vector2d(c.forest_goals[2 * i], c.forest_goals[2 * i + 1]),
                                c.route.altitude_m, c.goal_clearance_m);
    }
    if (!c.onboard()) {
      w.waypoints = examples::PlanForestRoute(w.built.scene, f, c.forest_start, w.goals.col(n - 1).head<2>(), c.route);
    }
    w.wind = c.forest_wind;
  }
  return world;
}

struct Mission {
  std::unique_ptr<examples::SimulatedFlight> flight;
  examples::MissionOutcome outcome{};
  bool reached = false, collision = false;
  examples::LioSummary lio{};
  // The onboard map, judged against the true scene: its occupied voxels, and how many of their
  // centres lie within 0.3 m of a true surface.
  double map_occupied = 0, map_on_surface = 0;
};

Mission Fly(const NavigateConfig& c, const World& world, examples::FlightParams flight, std::uint64_t seed,
            const std::string& label, const std::string& ply_path, bool progress,
            const std::filesystem::path& replay_dir = {}) {
  std::shared_ptr<const systems::planning::Trajectory> trajectory;
  double end = 0;
  if (c.onboard()) {
    trajectory = std::make_shared<systems::planning::HoverTrajectory>(world.start);
    flight.stack.use_onboard_map = true;
    flight.stack.use_local_planner = true;
    flight.stack.mission.waypoints = world.goals;
    flight.stack.mission.start_time_s = c.hover_before_s;
    end = c.timeout_s;
  } else {
    const auto minco = std::shared_ptr(systems::planning::MakeMincoTrajectory(world.waypoints, c.minco));
    trajectory = minco;
    end = minco->end_time() + c.hover_after_s;
  }
  if (c.max_time_s > 0.0) end = std::min(end, c.max_time_s);
  examples::FlightSetup setup{flight, trajectory, world.start, seed};
  setup.wind = world.wind;
  setup.scene = &world.built.scene;
  setup.integrator = c.integrator;
  setup.progress = {label, end, progress};
  setup.replay_dir = replay_dir;
  setup.replay_study = "navigate";
  Mission m{std::make_unique<examples::SimulatedFlight>(setup)};
  m.flight->EnableMapCoverage(world.built.scene);  // the judge's; nothing without the onboard map
  const Eigen::Vector3d last = world.goals.col(world.goals.cols() - 1);
  std::function<bool()> done;
  if (c.onboard()) {
    done = [&] { return (m.flight->TrueState().p_W - last).norm() <= c.goal_tolerance_m; };
  }
  m.flight->FlySampled(end, c.sample_s, done);
  m.flight->Finish();
  if (c.onboard()) {
    const examples::PlannedMissionOutcome o = examples::EvaluatePlannedMission(
        m.flight->trace(), world.goals, *world.truth, c.goal_tolerance_m, c.vehicle_radius_m);
    m.outcome = o.mission;
    m.reached = o.reached;
    m.collision = o.collision;
  } else {
    m.outcome = examples::EvaluateMission(m.flight->trace(), *trajectory, world.waypoints, *world.truth,
                                          c.tolerance_m);
    m.reached = m.outcome.complete;
    m.collision = m.outcome.min_clearance_m < c.vehicle_radius_m;
  }
  m.lio = m.flight->SummarizeLio(ply_path);
  if (const systems::mapping::OccupancyMap* map = m.flight->onboard_map()) {
    for (const systems::mapping::VoxelKey& k : map->OccupiedVoxels()) {
      ++m.map_occupied;
      m.map_on_surface += world.truth->Distance(map->CenterOf(k), 1.0) <= 0.3 ? 1 : 0;
    }
  }
  return m;
}

void SetFlightResults(study::Results* r, const std::string& prefix, const Mission& m, double nmpc_period_ms) {
  const examples::MissionOutcome& o = m.outcome;
  const examples::SimulatedFlight& f = *m.flight;
  r->Set(prefix + "reached", m.reached);
  r->Set(prefix + "collision", m.collision);
  r->Set(prefix + "success", m.reached && !m.collision);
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
  if (const std::vector<double>* plan_ms = f.plan_ms()) {
    const Eigen::VectorXd s = f.PlannerStatusNow();
    using namespace systems::planning;
    r->Set(prefix + "planner.attempts", s[kPlannerAttempts]);
    r->Set(prefix + "planner.replans", s[kPlannerPlans]);
    r->Set(prefix + "planner.failures", s[kPlannerFailures]);
    r->Set(prefix + "planner.braking_stops", s[kPlannerBrakes]);
    r->Set(prefix + "planner.collision_triggers", s[kPlannerCollisionTriggers]);
    study::SetPercentiles(r, prefix + "planner.plan_ms", *plan_ms);
    r->Set(prefix + "planner.goals_passed", f.MissionStatusNow()[kMissionIndex]);
  }
  if (const systems::mapping::OccupancyMap* map = f.onboard_map()) {
    r->Set(prefix + "onboard_map.frames", static_cast<long long>(f.map_insert_ms().size()));
    r->Set(prefix + "onboard_map.occupied_voxels", m.map_occupied);
    // The judge's check (the true scene): the share of the occupied voxels within 0.3 m of a
    // true surface (half a voxel's diagonal at 0.2 m is 0.17 m).
    r->Set(prefix + "onboard_map.on_true_surface_fraction",
           m.map_occupied > 0 ? std::optional<double>(m.map_on_surface / m.map_occupied) : std::nullopt);
    r->Set(prefix + "onboard_map.memory_bytes", static_cast<long long>(map->memory_bytes()));
    study::SetPercentiles(r, prefix + "onboard_map.insert_ms", f.map_insert_ms());
    // The judge's (the true scene): the share of the true surface voxels within 3 m of the
    // flown path (1 m above or below it) that the map held occupied while they were in its
    // window (examples/support/map_coverage.h).
    r->Set(prefix + "map_coverage.fraction", f.map_coverage());
    r->Set(prefix + "map_coverage.surface_voxels", f.map_coverage_surface_voxels());
    r->Set(prefix + "map_coverage.caught_voxels", f.map_coverage_caught_voxels());
  }
  r->Set(prefix + "wall_s", f.wall_s());
  r->Set(prefix + "replay_wall_s", f.replay_wall_s());  // of wall_s: sampling the replay (0: off)
  const double flown = f.trace().t.empty() ? 0.0 : f.trace().t.back() - f.trace().t.front();
  r->Set(prefix + "real_time_factor", f.wall_s() > 0 ? std::optional<double>(flown / f.wall_s()) : std::nullopt);
}

void Run(const study::StudyOptions& options, const NavigateConfig& c, study::Results* results) {
  const bool progress = !options.quiet();  // the flights' progress bars
  const double period_ms = 1e3 / c.flight.stack.nmpc.rate_hz;
  const auto wall0 = std::chrono::steady_clock::now();
  if (c.study == "campaign") {
    examples::RunCampaign(options, c.campaign, results);
    return;
  }
  const std::string scene = c.study == "spin_rates" ? "garage" : c.scene.name;
  const std::unique_ptr<const World> made = MakeWorld(c, scene);
  const World& world = *made;
  results->Set("scene", scene);
  results->Set("scene_seed", static_cast<long long>(c.scene.seed));
  if (scene == "forest") results->Set("density_trees_per_m2", c.scene.density_trees_per_m2);
  results->Set("mission_planner", c.planner);
  results->Set("estimator", c.flight.estimator_name());
  results->Set("start_m", std::vector<double>(world.start.data(), world.start.data() + 3));
  results->Set("goals_m", std::vector<double>(world.goals.data(), world.goals.data() + world.goals.size()));

  if (c.study == "mission") {
    const Mission m = Fly(c, world, c.flight, options.seed(), scene, (options.out_dir() / "map.ply").string(),
                          progress, options.out_dir() / "replay");
    const examples::MissionOutcome& o = m.outcome;
    SetFlightResults(results, "", m, period_ms);
    // The goals are the whole mission's: a shortened run (max_time_s) assesses none (null).
    const bool shortened = c.max_time_s > 0.0 && !m.reached;
    const auto goal = [&](const std::string& key, std::optional<bool> met) {
      results->Set("goals." + key, shortened ? std::nullopt : met);
    };
    if (scene == "garage") {
      results->Set("paper.path_length_m", c.paper_path);
      results->Set("paper.duration_s", c.paper_duration);
      goal("duration_within_paper", m.reached && o.duration_s <= c.paper_duration);
    }
    goal("mission_complete", m.reached);
    goal("no_collision", !m.collision);
    goal("clearance_above_0_2_m", o.min_clearance_m > 0.2);
    goal("ate_at_most_0_05_m", o.ate_m <= 0.05);
    goal("drift_at_most_0_5_pct", o.drift_pct ? std::optional(*o.drift_pct <= 0.5) : std::nullopt);
    if (const std::vector<double>* plan_ms = m.flight->plan_ms()) {
      goal("replan_median_at_most_2_ms", !plan_ms->empty() && study::Percentile(*plan_ms, 0.5) <= 2.0);
      goal("replan_p99_at_most_5_ms", !plan_ms->empty() && study::Percentile(*plan_ms, 0.99) <= 5.0);
    }
    examples::WriteMissionFiles(results, options.out_dir(), "", m.flight->trace(), o, m.lio.map);
    const std::vector<double>& lio = m.flight->lio_frame_ms();
    if (!options.quiet()) {
      std::printf("%s (%s): %s%s in %.1f s, %.1f m, min clearance %.2f m, ATE %.4f m, drift %.3f %%, max tracking "
                  "%.3f m, LIO median %.2f ms p99 %.2f ms, map %.0f points (%.1f MB)\n", scene.c_str(),
                  c.planner.c_str(), m.reached ? "reached" : "NOT reached", m.collision ? ", COLLISION" : "",
                  o.duration_s, o.path_length_m, o.min_clearance_m, o.ate_m, o.drift_pct.value_or(NAN),
                  o.max_tracking_error_m.value_or(NAN), study::Percentile(lio, 0.5), study::Percentile(lio, 0.99),
                  m.lio.map_points, m.lio.map_bytes / 1e6);
      if (const std::vector<double>* plan_ms = m.flight->plan_ms()) {
        const Eigen::VectorXd s = m.flight->PlannerStatusNow();
        std::printf("planner: %.0f plans, %.0f failures, %.0f braking stops, %.0f on new occupancy; plan median %.2f ms "
                    "p99 %.2f ms max %.2f ms\n", s[systems::planning::kPlannerPlans],
                    s[systems::planning::kPlannerFailures], s[systems::planning::kPlannerBrakes],
                    s[systems::planning::kPlannerCollisionTriggers], study::Percentile(*plan_ms, 0.5),
                    study::Percentile(*plan_ms, 0.99), *std::max_element(plan_ms->begin(), plan_ms->end()));
      }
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
                            (options.out_dir() / ("map_" + key + ".ply")).string(), progress,
                            i == 0 ? options.out_dir() / "replay" : std::filesystem::path());  // the first plate's
      SetFlightResults(results, "spin_rates." + key + ".", m, period_ms);
      if (i < c.paper_spins.size()) results->Set("spin_rates." + key + ".paper_spin_rate_rad_s", c.paper_spins[i]);
      examples::WriteMissionFiles(results, options.out_dir(), "_" + key, m.flight->trace(), m.outcome, m.lio.map);
      ates.push_back(m.outcome.ate_m);
      spins.push_back(m.flight->trim_yaw_rate_rad_s());
      if (!options.quiet()) {
        std::printf("plates %s: spin %.2f rad/s, ATE %.4f m, drift %.3f %%, %s, clearance %.2f m\n", key.c_str(),
                    spins.back(), ates.back(), m.outcome.drift_pct.value_or(NAN),
                    m.reached ? "reached" : "NOT reached", m.outcome.min_clearance_m);
      }
    }
    results->Set("spin_rates.plates_mm", c.plates_mm);
    results->Set("spin_rates.spin_rate_rad_s", spins);
    results->Set("spin_rates.ate_rmse_m", ates);
  }
  results->Set("wall_s", std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count() / 1e3);
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
