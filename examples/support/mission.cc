#include "examples/support/mission.h"

#include <algorithm>
#include <stdexcept>

#include "examples/support/scene_clearance.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/study/csv_table.h"

namespace spinner::examples {

MissionWorld MakeMissionWorld(const std::string& scene, const Eigen::Matrix3Xd& garage_waypoints,
                              const Eigen::Vector2d& forest_start, const Eigen::Vector2d& forest_goal,
                              const ForestRouteOptions& route, const physics::WindFieldParams& forest_wind) {
  MissionWorld w;
  if (scene == "garage") {
    w.scene = physics::MakeGarage(physics::GarageOptions{});
    w.waypoints = garage_waypoints;
  } else if (scene == "forest") {
    physics::ForestOptions f;
    f.clearing_radius_m = 3.0;
    f.clear_x_m = forest_start.x();
    f.clear_y_m = forest_start.y();
    w.scene = physics::MakeForest(f);
    w.waypoints = PlanForestRoute(w.scene, f, forest_start, forest_goal, route);
    w.wind = forest_wind;
  } else {
    throw std::invalid_argument("MakeMissionWorld: unknown scene '" + scene + "' (garage or forest)");
  }
  return w;
}

namespace {

// What both judges read from every sample: the clearance of the true position and each
// waypoint's closest approach; and, at the end, the passed waypoints and the estimate's errors.
void JudgeSamples(const FlightTrace& r, const Eigen::Matrix3Xd& waypoints, const SceneClearance& truth,
                  MissionOutcome* m) {
  m->waypoint_miss_m.assign(static_cast<size_t>(waypoints.cols()), 1e9);
  m->min_clearance_m = 1e9;
  for (size_t k = 0; k < r.t.size(); ++k) {
    const Eigen::Vector3d p(r.true_x[k], r.true_y[k], r.true_z[k]);
    m->clearance_m.push_back(truth.Distance(p, 5.0));
    m->min_clearance_m = std::min(m->min_clearance_m, m->clearance_m.back());
    for (Eigen::Index i = 0; i < waypoints.cols(); ++i) {
      double& miss = m->waypoint_miss_m[static_cast<size_t>(i)];
      miss = std::min(miss, (p - waypoints.col(i)).norm());
    }
  }
}

void FinishOutcome(const FlightTrace& r, double tolerance_m, MissionOutcome* m) {
  for (const double miss : m->waypoint_miss_m) m->waypoints_passed += miss <= tolerance_m ? 1 : 0;
  m->ate_m = r.EstimationRms();
  m->end_point_error_m = r.estimation_error.empty() ? 0.0 : r.estimation_error.back();
  if (m->path_length_m >= 1.0) m->drift_pct = 100.0 * m->end_point_error_m / m->path_length_m;
}

}  // namespace

MissionOutcome EvaluateMission(const FlightTrace& r, const systems::planning::Trajectory& trajectory,
                               const Eigen::Matrix3Xd& waypoints, const SceneClearance& truth,
                               double tolerance_m) {
  MissionOutcome m;
  JudgeSamples(r, waypoints, truth, &m);
  const double t0 = trajectory.start_time(), t1 = trajectory.end_time();
  for (size_t k = 0; k < r.t.size(); ++k) {
    if (r.t[k] >= t0 && r.t[k] <= t1) {
      m.max_tracking_error_m = std::max(m.max_tracking_error_m.value_or(0.0), r.tracking_error[k]);
    }
  }
  // The reference's length over the flown part (sampled finely).
  const double end = r.t.empty() ? t0 : r.t.back();
  const double t_fly_end = std::clamp(end, t0, t1);
  m.truncated = end < t1;
  Eigen::Vector3d prev = trajectory.Eval(t0).position;
  for (double t = t0 + 0.01; t <= t_fly_end + 1e-9; t += 0.01) {
    const Eigen::Vector3d p = trajectory.Eval(t).position;
    m.path_length_m += (p - prev).norm();
    prev = p;
  }
  m.duration_s = t_fly_end - t0;
  FinishOutcome(r, tolerance_m, &m);
  m.complete = m.waypoints_passed == static_cast<int>(waypoints.cols());
  return m;
}

PlannedMissionOutcome EvaluatePlannedMission(const FlightTrace& r, const Eigen::Matrix3Xd& goals,
                                             const SceneClearance& truth, double tolerance_m,
                                             double vehicle_radius_m) {
  if (goals.cols() < 1) throw std::invalid_argument("EvaluatePlannedMission: no goals");
  PlannedMissionOutcome out;
  MissionOutcome& m = out.mission;
  JudgeSamples(r, goals, truth, &m);
  const Eigen::Vector3d last = goals.col(goals.cols() - 1);
  std::size_t end = r.t.size();
  for (size_t k = 0; k < r.t.size(); ++k) {
    const Eigen::Vector3d p(r.true_x[k], r.true_y[k], r.true_z[k]);
    m.max_tracking_error_m = std::max(m.max_tracking_error_m.value_or(0.0), r.tracking_error[k]);
    if (k > 0 && end == r.t.size()) {
      m.path_length_m += (p - Eigen::Vector3d(r.true_x[k - 1], r.true_y[k - 1], r.true_z[k - 1])).norm();
    }
    if (end == r.t.size() && (p - last).norm() <= tolerance_m) end = k;
  }
  out.reached = end < r.t.size();
  m.complete = out.reached;
  m.truncated = !out.reached;
  out.reached_time_s = r.t.empty() ? 0.0 : r.t[std::min(end, r.t.size() - 1)];
  m.duration_s = r.t.empty() ? 0.0 : out.reached_time_s - r.t.front();
  out.collision = m.min_clearance_m < vehicle_radius_m;
  FinishOutcome(r, tolerance_m, &m);
  return out;
}

void WriteMissionFiles(study::Results* results, const std::filesystem::path& dir, const std::string& tag,
                       const FlightTrace& r, const MissionOutcome& outcome, const std::vector<Eigen::Vector3f>& map) {
  study::CsvTable trajectories, top;
  for (const char* name : {"t", "ref_x_m", "ref_y_m", "ref_z_m", "est_x_m", "est_y_m", "est_z_m", "true_x_m",
                           "true_y_m", "true_z_m", "estimation_error_m", "tracking_error_m"}) {
    trajectories.Add(name, r.Column(name));
  }
  trajectories.Add("clearance_m", outcome.clearance_m);
  for (const char* name : {"lio_matched", "lio_residual_m", "yaw_rate_rad_s"}) trajectories.Add(name, r.Column(name));
  trajectories.Write(dir / ("trajectories" + tag + ".csv"));
  // The band around the reference's median height (its extremes would let a climb over an
  // obstacle pull the ceiling into view).
  std::vector<double> heights = r.ref_z;
  std::nth_element(heights.begin(), heights.begin() + heights.size() / 2, heights.end());
  const double z_lo = heights[heights.size() / 2] - 0.8;
  const double z_hi = heights[heights.size() / 2] + 0.8;
  std::vector<double> map_x, map_y;
  for (const Eigen::Vector3f& p : map) {
    if (p.z() < z_lo || p.z() > z_hi) continue;
    map_x.push_back(p.x());
    map_y.push_back(p.y());
  }
  top.Add("map_x_m", map_x);
  top.Add("map_y_m", map_y);
  for (const char* name : {"ref_x_m", "ref_y_m", "est_x_m", "est_y_m", "true_x_m", "true_y_m"}) {
    top.Add(name, r.Column(name));
  }
  top.Write(dir / ("top_view" + tag + ".csv"));
  results->AddFigure({"top_view" + tag + ".png", "top_view" + tag + ".csv", "t", top.names(),
                      "LIO map at flight height (top view), reference, estimated and true paths", "", "", false,
                      false, "map"});
  results->AddFigure({"estimation_error" + tag + ".png", "trajectories" + tag + ".csv", "t",
                      {"estimation_error_m", "tracking_error_m"},
                      "Estimation error |p_est - p_true| and tracking error |p_true - p_ref|", "t [s]", "error [m]"});
}

}  // namespace spinner::examples
