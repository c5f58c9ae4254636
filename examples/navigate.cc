// spinner-navigate: autonomous waypoint missions on LiDAR-inertial odometry (paper Sec. IV-C,
// IV-D; issue 7). SPINNER flies a MINCO trajectory through sparse waypoints in a parking
// garage (the paper: 63 m in 125 s, > 1000 m^2, no external positioning) or a windy forest,
// with the full stack on its own estimate:
//
//   waypoints -> [MINCO] -> [TrajectorySource] -> [Nmpc] -> [Indi] --rpm_cmd--> [SpinnerPlant] <- [WindField]
//                                                   ^ state      ^ gyro, rpm        |
//                                [LidarInertialOdometry] <--imu-- [Mid-360 IMU] <---+
//                                         ^------points------ [Lidar in the scene] <+
//   (diagrams/spinner: AddSimulatedVehicle with a scene + AddFlightStack with Estimator::kLio)
//
// Nothing from the ground truth reaches the controller but the start pose, which defines the
// map's frame (as a real mission's first LiDAR frame does). The truth is only recorded.
//
// Scenes (physics/scene_generators.h): garage -- the default GarageOptions (40 x 30 m,
// 1200 m^2, ceiling 2.6 m, pillars every 8 m, 60 % of the bays taken); the route runs along
// the south aisle between the pillars, crosses in the car-free strip at the east wall and
// comes back along the north aisle: 63 m, at 1.4 m. (The garage has no other car-free
// crossing but over the ramp at the west wall, which makes any closed loop ~85 m; the paper's
// figure gives a path length, not a loop, so the route is a U of the paper's length.) forest --
// the default ForestOptions (60 x 60 m, 0.1 trees/m^2, uneven terrain) with a clearing at the
// start; the route from the clearing to a point ~50 m away is planned through the trunks on a
// grid (examples/support/forest_route.h) at 1.6 m above the terrain, flown in a mean wind with
// Dryden turbulence.
//
// results.json: path_length_m, duration_s, mission_complete (every waypoint passed within
// waypoint_tolerance_m by the true position), min_clearance_m (the true CoM's closest approach
// to the scene's triangles), ate_rmse_m (RMS of |p_est - p_true| over the flight), drift_pct
// (the end point's error over the path length), max_tracking_error_m (|p_true - p_ref|),
// lio_ms {median, p99}, map_points, map_bytes, nmpc figures; with study = spin_rates the
// garage mission at each plate width (20, 30, 40 mm: 15.2, 9.3, 5.4 rad/s in the paper) under
// spin_rates.<mm>.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <numeric>
#include <stdexcept>
#include <string>
#include <vector>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/study/config_values.h"
#include "spinner/study/csv_writer.h"
#include "examples/support/flight_config.h"
#include "examples/support/forest_route.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/results.h"
#include "examples/support/scene_clearance.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/planning/minco_trajectory.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using study::Config;
using study::Positive;
using study::Vector3;
using physics::SpinnerParams;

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
const study::StudySpec& Spec() {
  static const study::StudySpec spec{
      "navigate",
      "Autonomous waypoint missions (paper Sec. IV-C/D): a MINCO trajectory through sparse "
      "waypoints in a parking garage (63 m) or a windy forest (~50 m), flown by NMPC + INDI on "
      "the vehicle's own LiDAR-inertial odometry; reports completion, clearance, ATE, drift, "
      "tracking error, LIO timing and the map. study=spin_rates: the garage at three plates.",
      std::string(physics::DefaultSpinnerYaml()) + kStudyYaml + examples::FlightConfigYaml("lio", false)};
  return spec;
}

struct MissionConfig {
  std::string scene;
  Eigen::Matrix3Xd garage_waypoints;
  Eigen::Vector2d forest_start, forest_goal;
  double forest_altitude = 1.6, forest_clearance = 0.9;
  int order = 4;
  double v_max = 0.8, a_max = 0.6, hover_before = 2, hover_after = 3, tolerance = 0.3;
  double max_time = 0, sample_s = 0.02, step_s = 1e-3;
  std::string integrator;
  std::vector<double> plates_mm, paper_spins;
  double paper_path = 63, paper_duration = 125;
  physics::WindFieldParams forest_wind;
};

Eigen::Vector2d Vector2(const study::Config& c, const std::string& key) {
  const auto v = c.GetDoubles(key);
  if (v.size() != 2) c.ThrowInvalid(key, "needs two numbers");
  return Eigen::Vector2d(v[0], v[1]);
}

MissionConfig ReadMission(const study::Config& c) {
  MissionConfig m;
  m.scene = c.GetString("scene");
  if (m.scene != "garage" && m.scene != "forest") c.ThrowInvalid("scene", "must be garage or forest");
  const auto w = c.GetDoubles("mission.garage_waypoints_m");
  if (w.size() < 6 || w.size() % 3 != 0) {
    c.ThrowInvalid("mission.garage_waypoints_m", "needs x, y, z triples, at least two");
  }
  m.garage_waypoints = Eigen::Map<const Eigen::Matrix3Xd>(w.data(), 3, static_cast<Eigen::Index>(w.size() / 3));
  m.forest_start = Vector2(c, "mission.forest_start_xy_m");
  m.forest_goal = Vector2(c, "mission.forest_goal_xy_m");
  m.forest_altitude = study::Positive(c, "mission.forest_altitude_m");
  m.forest_clearance = study::Positive(c, "mission.forest_clearance_m");
  m.order = c.GetInt("mission.minco_order");
  if (m.order != 3 && m.order != 4) c.ThrowInvalid("mission.minco_order", "must be 3 (jerk) or 4 (snap)");
  m.v_max = study::Positive(c, "mission.max_velocity_m_s");
  m.a_max = study::Positive(c, "mission.max_acceleration_m_s2");
  m.hover_before = study::Positive(c, "mission.hover_before_s");
  m.hover_after = study::Positive(c, "mission.hover_after_s");
  m.tolerance = study::Positive(c, "mission.waypoint_tolerance_m");
  m.max_time = c.GetDouble("mission.max_time_s");
  if (!(m.max_time >= 0.0)) c.ThrowInvalid("mission.max_time_s", "must be >= 0");
  m.sample_s = study::Positive(c, "mission.sample_period_s");
  m.step_s = study::Positive(c, "mission.step_s");
  if (!(m.step_s <= m.sample_s)) c.ThrowInvalid("mission.step_s", "must be at most mission.sample_period_s");
  m.integrator = c.GetString("mission.integrator");
  const auto& names = systems::IntegratorNames();
  if (std::find(names.begin(), names.end(), m.integrator) == names.end()) {
    c.ThrowInvalid("mission.integrator", "unknown integrator");
  }
  m.plates_mm = c.GetDoubles("mission.spin_rate_plates_mm");
  m.paper_spins = c.GetDoubles("mission.paper.spin_rates_rad_s");
  for (double mm : m.plates_mm) {
    if (!(mm > 0.0)) c.ThrowInvalid("mission.spin_rate_plates_mm", "widths must be positive");
  }
  m.paper_path = study::Positive(c, "mission.paper.garage_path_m");
  m.paper_duration = study::Positive(c, "mission.paper.garage_duration_s");
  m.forest_wind.constant_m_s = study::Vector3(c, "forest_wind.constant_m_s");
  m.forest_wind.dryden.enabled = true;
  m.forest_wind.dryden.sigma_m_s = study::Vector3(c, "forest_wind.sigma_m_s");
  m.forest_wind.dryden.length_scale_m = study::Vector3(c, "forest_wind.length_scale_m");
  m.forest_wind.dryden.convection_speed_m_s = study::Positive(c, "forest_wind.convection_speed_m_s");
  try {
    physics::ValidateWindFieldParams(m.forest_wind);
  } catch (const std::invalid_argument& e) {
    c.ThrowInvalid("forest_wind", e.what());
  }
  return m;
}

// --- The world and the route ------------------------------------------------------------------

struct World {
  physics::Scene scene;
  Eigen::Matrix3Xd waypoints;
  physics::WindFieldParams wind;
  std::string name;
};

World MakeWorld(const MissionConfig& m) {
  World w;
  w.name = m.scene;
  if (m.scene == "garage") {
    w.scene = physics::MakeGarage(physics::GarageOptions{});
    w.waypoints = m.garage_waypoints;
  } else {
    physics::ForestOptions f;
    f.clearing_radius_m = 3.0;
    f.clear_x_m = m.forest_start.x();
    f.clear_y_m = m.forest_start.y();
    w.scene = physics::MakeForest(f);
    examples::ForestRouteOptions r;
    r.altitude_m = m.forest_altitude;
    r.clearance_m = m.forest_clearance;
    w.waypoints = examples::PlanForestRoute(w.scene, f, m.forest_start, m.forest_goal, r);
    w.wind = m.forest_wind;
  }
  return w;
}

// --- One flight ---------------------------------------------------------------------------

struct Flight {
  std::vector<double> t, ref_x, ref_y, ref_z, est_x, est_y, est_z, true_x, true_y, true_z;
  std::vector<double> est_err, track_err, clearance, lio_matched, lio_residual, yaw_rate;
  std::vector<double> lio_ms, solve_ms;
  double path_length = 0, duration = 0, wall_s = 0, spin0 = 0, nmpc_failures = 0, skipped = 0;
  double map_points = 0, map_bytes = 0, frames = 0, min_clearance = 1e9;
  bool complete = false;
  int waypoints_passed = 0, waypoints = 0;
  std::vector<double> waypoint_miss_m;
  std::vector<Eigen::Vector3f> map;  ///< the LIO's map at the end
  std::shared_ptr<systems::planning::MincoTrajectory> trajectory;
};

Flight Fly(const SpinnerParams& vehicle, const World& world, const MissionConfig& m,
           diagrams::FlightStackParams stack_params, std::uint64_t seed, const std::string& label,
           const std::string& ply_path, bool progress) {
  systems::planning::MincoTrajectoryOptions mo;
  mo.order = m.order;
  mo.start_time_s = m.hover_before;
  mo.time_allocation.max_velocity_m_s = m.v_max;
  mo.time_allocation.max_acceleration_m_s2 = m.a_max;
  std::shared_ptr<systems::planning::MincoTrajectory> traj =
      systems::planning::MakeMincoTrajectory(world.waypoints, mo);

  diagrams::SimulatedVehicleParams vp;
  vp.vehicle = vehicle;
  vp.wind = world.wind;
  vp.seed = seed;
  const double spin0 = physics::SpinnerPlant(vehicle).CalcSteadyYawRate();
  const Eigen::Vector3d p0 = world.waypoints.col(0);
  examples::PrepareLioFlight(world.scene, p0, spin0, &vp, &stack_params);
  systems::DiagramBuilder builder;
  const diagrams::SimulatedVehicle v = diagrams::AddSimulatedVehicle(&builder, vp);
  const diagrams::FlightStack stack = diagrams::AddFlightStack(&builder, traj, stack_params);
  diagrams::ConnectFlightStack(&builder, v, stack);
  auto diagram = builder.Build();

  systems::Simulator sim(*diagram);
  systems::Context& root = sim.get_mutable_context();
  systems::Context* plant_context = &diagram->GetMutableSubsystemContext(*v.plant, &root);
  Flight f;
  f.trajectory = traj;
  f.spin0 = diagrams::SetTrimmedSpinningHover(*v.plant, plant_context, p0);
  systems::IntegratorConfig config;
  config.step = m.step_s;
  sim.set_integrator(systems::MakeIntegrator(m.integrator, config));

  const systems::Context& nmpc_context = diagram->GetSubsystemContext(*stack.nmpc, root);
  const systems::OutputPort& stats_port = stack.nmpc->get_stats_output_port();
  const systems::Context* lio_context = stack.lio ? &diagram->GetSubsystemContext(*stack.lio, root) : nullptr;
  double end = traj->end_time() + m.hover_after;
  if (m.max_time > 0.0) end = std::min(end, m.max_time);
  study::ProgressBar bar(label, end, progress);
  double last_solves = 0, last_frames = 0;
  sim.set_monitor([&](const systems::Context& c) {
    bar.Update(c.get_time());
    const Eigen::VectorXd& stats = stats_port.Eval(nmpc_context);
    if (stats[systems::NmpcStats::kSolves] != last_solves) {
      last_solves = stats[systems::NmpcStats::kSolves];
      f.solve_ms.push_back(stats[systems::NmpcStats::kSolveMs]);
    }
    if (lio_context != nullptr) {
      const Eigen::VectorXd& h = stack.lio->get_health_output_port().Eval(*lio_context);
      if (h[systems::estimators::kHealthFrames] != last_frames) {
        last_frames = h[systems::estimators::kHealthFrames];
        f.lio_ms.push_back(h[systems::estimators::kHealthWallMs]);
      }
    }
  });
  sim.Initialize();

  const examples::SceneClearance clearance(world.scene);
  f.waypoints = static_cast<int>(world.waypoints.cols());
  f.waypoint_miss_m.assign(static_cast<size_t>(f.waypoints), 1e9);
  const systems::Context& stack_root = root;
  auto record = [&](double t) {
    const physics::SpinnerState st = v.plant->GetSpinnerState(*plant_context);
    const Eigen::VectorXd& est = stack.estimate->Eval(diagram->GetSubsystemContext(stack.estimate->get_system(), stack_root));
    const Eigen::Vector3d ref = traj->Eval(t).position;
    f.t.push_back(t);
    f.ref_x.push_back(ref.x()), f.ref_y.push_back(ref.y()), f.ref_z.push_back(ref.z());
    const Eigen::Vector3d est_p = vehicle::BodyState::Position(est);
    f.est_x.push_back(est_p.x()), f.est_y.push_back(est_p.y()), f.est_z.push_back(est_p.z());
    f.true_x.push_back(st.p_W.x()), f.true_y.push_back(st.p_W.y()), f.true_z.push_back(st.p_W.z());
    f.est_err.push_back((est_p - st.p_W).norm());
    f.track_err.push_back((st.p_W - ref).norm());
    f.yaw_rate.push_back(st.w_B.z());
    const double d = clearance.Distance(st.p_W, 5.0);
    f.clearance.push_back(d);
    f.min_clearance = std::min(f.min_clearance, d);
    for (int i = 0; i < f.waypoints; ++i) {
      double& miss = f.waypoint_miss_m[static_cast<size_t>(i)];
      miss = std::min(miss, (st.p_W - world.waypoints.col(i)).norm());
    }
    if (lio_context != nullptr) {
      const Eigen::VectorXd& h = stack.lio->get_health_output_port().Eval(*lio_context);
      f.lio_matched.push_back(h[systems::estimators::kHealthPointsMatched]);
      f.lio_residual.push_back(h[systems::estimators::kHealthResidualRms]);
    }
  };
  const auto wall0 = std::chrono::steady_clock::now();
  record(0.0);
  for (int k = 1;; ++k) {
    const double t = std::min(k * m.sample_s, end);
    sim.AdvanceTo(t);
    record(t);
    if (t >= end) break;
  }
  bar.Finish();
  f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  f.nmpc_failures = stats_port.Eval(nmpc_context)[systems::NmpcStats::kFailures];
  // The reference's length over the flown part (sampled finely).
  const double t_fly_end = std::min(traj->end_time(), end);
  Eigen::Vector3d prev = traj->Eval(traj->start_time()).position;
  for (double t = traj->start_time() + 0.01; t <= t_fly_end + 1e-9; t += 0.01) {
    const Eigen::Vector3d p = traj->Eval(t).position;
    f.path_length += (p - prev).norm();
    prev = p;
  }
  f.duration = t_fly_end - traj->start_time();
  f.waypoints_passed = 0;
  for (double miss : f.waypoint_miss_m) f.waypoints_passed += miss <= m.tolerance ? 1 : 0;
  f.complete = f.waypoints_passed == f.waypoints;
  if (lio_context != nullptr) {
    const systems::estimators::LioFilter& filter = stack.lio->filter(*lio_context);
    f.map_points = static_cast<double>(filter.map().size());
    f.map_bytes = static_cast<double>(filter.map().memory_bytes());
    f.frames = static_cast<double>(filter.frames_processed());
    f.skipped = static_cast<double>(filter.frames_skipped());
    if (!ply_path.empty()) filter.map().WritePly(ply_path);
    filter.map().CopyPoints(&f.map);
  }
  return f;
}

struct Metrics {
  double ate = 0, drift_pct = 0, max_track = 0, end_err = 0;
};

Metrics Evaluate(const Flight& f) {
  Metrics m;
  double sum2 = 0;
  for (double e : f.est_err) sum2 += e * e;
  m.ate = std::sqrt(sum2 / std::max<size_t>(f.est_err.size(), 1));
  m.end_err = f.est_err.back();
  m.drift_pct = 100.0 * m.end_err / std::max(f.path_length, 1e-9);
  const double t0 = f.trajectory->start_time(), t1 = f.trajectory->end_time();
  for (size_t k = 0; k < f.t.size(); ++k) {
    if (f.t[k] >= t0 && f.t[k] <= t1) m.max_track = std::max(m.max_track, f.track_err[k]);
  }
  return m;
}

void SetFlightResults(study::Results* r, const std::string& prefix, const Flight& f, const Metrics& m,
                      double nmpc_budget_ms) {
  r->Set(prefix + "path_length_m", f.path_length);
  r->Set(prefix + "duration_s", f.duration);
  r->Set(prefix + "mission_complete", f.complete);
  r->Set(prefix + "waypoints_passed", static_cast<long long>(f.waypoints_passed));
  r->Set(prefix + "waypoints", static_cast<long long>(f.waypoints));
  r->Set(prefix + "max_waypoint_miss_m", *std::max_element(f.waypoint_miss_m.begin(), f.waypoint_miss_m.end()));
  r->Set(prefix + "min_clearance_m", f.min_clearance);
  r->Set(prefix + "ate_rmse_m", m.ate);
  r->Set(prefix + "drift_pct", m.drift_pct);
  r->Set(prefix + "end_point_error_m", m.end_err);
  r->Set(prefix + "max_tracking_error_m", m.max_track);
  r->Set(prefix + "lio_ms.median", study::Percentile(f.lio_ms, 0.5));
  r->Set(prefix + "lio_ms.p99", study::Percentile(f.lio_ms, 0.99));
  r->Set(prefix + "lio_ms.max", f.lio_ms.empty() ? 0.0 : *std::max_element(f.lio_ms.begin(), f.lio_ms.end()));
  r->Set(prefix + "lio_frames", f.frames);
  r->Set(prefix + "lio_frames_skipped", f.skipped);
  r->Set(prefix + "map_points", f.map_points);
  r->Set(prefix + "map_bytes", f.map_bytes);
  r->Set(prefix + "mean_yaw_rate_rad_s",
         f.yaw_rate.empty() ? 0.0 : std::accumulate(f.yaw_rate.begin(), f.yaw_rate.end(), 0.0) / f.yaw_rate.size());
  r->Set(prefix + "trim_yaw_rate_rad_s", f.spin0);
  r->Set(prefix + "nmpc_failures", f.nmpc_failures);
  study::SetSolveTimeStats(r, prefix + "nmpc", f.solve_ms, nmpc_budget_ms);
  r->Set(prefix + "wall_s", f.wall_s);
}

void WriteFlightFiles(study::Results* results, const std::filesystem::path& dir, const std::string& tag,
                      const Flight& f) {
  const std::string csv_name = "trajectories" + tag + ".csv";
  {
    study::CsvWriter csv(dir / csv_name,
                            {"t", "ref_x_m", "ref_y_m", "ref_z_m", "est_x_m", "est_y_m", "est_z_m", "true_x_m",
                             "true_y_m", "true_z_m", "estimation_error_m", "tracking_error_m", "clearance_m",
                             "lio_matched", "lio_residual_m", "yaw_rate_rad_s"});
    for (size_t k = 0; k < f.t.size(); ++k) {
      const bool lio = k < f.lio_matched.size();
      csv.AddRow({f.t[k], f.ref_x[k], f.ref_y[k], f.ref_z[k], f.est_x[k], f.est_y[k], f.est_z[k], f.true_x[k],
                  f.true_y[k], f.true_z[k], f.est_err[k], f.track_err[k], f.clearance[k],
                  lio ? f.lio_matched[k] : NAN, lio ? f.lio_residual[k] : NAN, f.yaw_rate[k]});
    }
    csv.Close();
  }
  // The top view: the map's points within 0.8 m of the flight's heights (walls, pillars,
  // cars, trunks; not the floor and the ceiling, which would cover everything), under the paths.
  const double z_lo = *std::min_element(f.ref_z.begin(), f.ref_z.end()) - 0.8;
  const double z_hi = *std::max_element(f.ref_z.begin(), f.ref_z.end()) + 0.8;
  std::vector<Eigen::Vector3f> map_points;
  for (const Eigen::Vector3f& p : f.map) {
    if (p.z() >= z_lo && p.z() <= z_hi) map_points.push_back(p);
  }
  const std::string top_name = "top_view" + tag + ".csv";
  {
    study::CsvWriter csv(dir / top_name,
                            {"map_x_m", "map_y_m", "ref_x_m", "ref_y_m", "est_x_m", "est_y_m", "true_x_m", "true_y_m"});
    const size_t n = std::max(map_points.size(), f.t.size());
    for (size_t k = 0; k < n; ++k) {
      const bool pm = k < map_points.size(), pt = k < f.t.size();
      csv.AddRow({pm ? map_points[k].x() : NAN, pm ? map_points[k].y() : NAN, pt ? f.ref_x[k] : NAN,
                  pt ? f.ref_y[k] : NAN, pt ? f.est_x[k] : NAN, pt ? f.est_y[k] : NAN, pt ? f.true_x[k] : NAN,
                  pt ? f.true_y[k] : NAN});
    }
    csv.Close();
  }
  study::FigureSpec top;
  top.file = "top_view" + tag + ".png";
  top.csv = top_name;
  top.kind = "map";
  top.y = {"map_x_m", "map_y_m", "ref_x_m", "ref_y_m", "est_x_m", "est_y_m", "true_x_m", "true_y_m"};
  top.title = "LIO map at flight height (top view), reference, estimated and true paths";
  results->AddFigure(top);
  study::FigureSpec err;
  err.file = "estimation_error" + tag + ".png";
  err.csv = csv_name;
  err.y = {"estimation_error_m", "tracking_error_m"};
  err.title = "Estimation error |p_est - p_true| and tracking error |p_true - p_ref|";
  err.xlabel = "t [s]";
  err.ylabel = "error [m]";
  results->AddFigure(err);
}

int Run(const study::StudyOptions& options) {
  const study::Config& config = options.config();
  SpinnerParams vehicle = physics::LoadSpinnerParams(config.Sub("spinner"));
  const MissionConfig m = ReadMission(config);
  const study::Config& stack_config = config;
  diagrams::FlightStackParams stack = examples::LoadFlightStackParams(stack_config, vehicle);
  const std::string study = config.GetString("study");
  if (study != "mission" && study != "spin_rates") config.ThrowInvalid("study", "must be mission or spin_rates");
  const bool progress = !options.quiet();
  const double budget_ms = 1e3 / stack.nmpc.rate_hz;
  const auto wall0 = std::chrono::steady_clock::now();
  study::Results results;
  results.Set("scene", study == "spin_rates" ? std::string("garage") : m.scene);
  results.Set("estimator", stack.estimator == diagrams::FlightStackParams::Estimator::kLio ? "lio" : "state_sensor");

  if (study == "mission") {
    const World world = MakeWorld(m);
    const std::string ply = "map.ply";
    const Flight f = Fly(vehicle, world, m, stack, options.seed(), m.scene, (options.out_dir() / ply).string(), progress);
    const Metrics e = Evaluate(f);
    SetFlightResults(&results, "", f, e, budget_ms);
    if (m.scene == "garage") {
      results.Set("paper.path_length_m", m.paper_path);
      results.Set("paper.duration_s", m.paper_duration);
      results.Set("goals.duration_within_paper", f.duration <= m.paper_duration);
    }
    results.Set("goals.mission_complete", f.complete);
    results.Set("goals.clearance_above_0_2_m", f.min_clearance > 0.2);
    results.Set("goals.ate_at_most_0_05_m", e.ate <= 0.05);
    results.Set("goals.drift_at_most_0_5_pct", e.drift_pct <= 0.5);
    WriteFlightFiles(&results, options.out_dir(), "", f);
    if (!options.quiet()) {
      std::printf("%s: %.1f m in %.1f s, complete %s, min clearance %.2f m, ATE %.4f m, drift %.3f %%, "
                  "max tracking %.3f m, LIO median %.2f ms p99 %.2f ms, map %.0f points (%.1f MB)\n",
                  m.scene.c_str(), f.path_length, f.duration, f.complete ? "yes" : "no", f.min_clearance, e.ate,
                  e.drift_pct, e.max_track, study::Percentile(f.lio_ms, 0.5), study::Percentile(f.lio_ms, 0.99),
                  f.map_points, f.map_bytes / 1e6);
    }
  } else {
    MissionConfig garage = m;
    garage.scene = "garage";
    const World world = MakeWorld(garage);
    std::vector<double> ates, spins;
    for (size_t i = 0; i < m.plates_mm.size(); ++i) {
      const double mm = m.plates_mm[i];
      SpinnerParams v = vehicle;
      v.plates_enabled = true;
      v.plate.width_m = 1e-3 * mm;
      const std::string key = std::to_string(static_cast<int>(std::lround(mm))) + "mm";
      diagrams::FlightStackParams s = examples::LoadFlightStackParams(stack_config, v);
      // The NMPC's yaw damping from this plate's steady spin.
      const double spin = physics::SpinnerPlant(v).CalcSteadyYawRate();
      s = diagrams::FlightStackParamsFor(s.model, spin, s);
      const std::string ply = "map_" + key + ".ply";
      const Flight f = Fly(v, world, garage, s, options.seed(), "plates " + key,
                           (options.out_dir() / ply).string(), progress);
      const Metrics e = Evaluate(f);
      SetFlightResults(&results, "spin_rates." + key + ".", f, e, budget_ms);
      if (i < m.paper_spins.size()) results.Set("spin_rates." + key + ".paper_spin_rate_rad_s", m.paper_spins[i]);
      WriteFlightFiles(&results, options.out_dir(), "_" + key, f);
      ates.push_back(e.ate);
      spins.push_back(f.spin0);
      if (!options.quiet()) {
        std::printf("plates %s: spin %.2f rad/s, ATE %.4f m, drift %.3f %%, complete %s, clearance %.2f m\n",
                    key.c_str(), f.spin0, e.ate, e.drift_pct, f.complete ? "yes" : "no", f.min_clearance);
      }
    }
    results.Set("spin_rates.plates_mm", m.plates_mm);
    results.Set("spin_rates.spin_rate_rad_s", spins);
    results.Set("spin_rates.ate_rmse_m", ates);
  }
  results.Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
  results.Write(options.out_dir(), options.name(), options.seed());
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, spinner::Spec(), spinner::Run);
}
