#include "examples/support/simulated_flight.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

#include "examples/support/flight_config.h"
#include "examples/support/stack_replay.h"
#include "spinner/diagrams/diagram_builder.h"
#include "spinner/study/csv_table.h"
#include "spinner/systems/controllers/nmpc.h"
#include "spinner/viewer/replay_writer.h"

namespace spinner::examples {
namespace {

double WallNow() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

}  // namespace

std::unique_ptr<physics::Scene> LoadLioSceneIfNeeded(const FlightParams& flight, const study::Config& config) {
  if (!flight.lio()) return nullptr;
  return std::make_unique<physics::Scene>(LoadLioScene(config));
}

std::vector<double> NmpcLog::FailureStatuses() const {
  std::vector<double> out;
  double before = 0.0;
  for (std::size_t i = 0; i < failures.size(); ++i) {
    if (failures[i] > before) out.push_back(status[i]);
    before = failures[i];
  }
  return out;
}

void NmpcLog::Append(const NmpcLog& o) {
  const auto append = [](std::vector<double>* a, const std::vector<double>& b) {
    a->insert(a->end(), b.begin(), b.end());
  };
  append(&t, o.t);
  append(&status, o.status);
  append(&iterations, o.iterations);
  append(&solve_ms, o.solve_ms);
  append(&failures, o.failures);
  append(&cost, o.cost);
}

void NmpcLog::Write(const std::filesystem::path& file) const {
  study::CsvTable table;
  table.Add("t", t);
  table.Add("status", status);
  table.Add("iterations", iterations);
  table.Add("solve_ms", solve_ms);
  table.Add("failures", failures);
  table.Add("cost", cost);
  table.Write(file);
}

double FlightTrace::MeanYawRate() const {
  return yaw_rate.empty() ? 0.0 : std::accumulate(yaw_rate.begin(), yaw_rate.end(), 0.0) / yaw_rate.size();
}

double FlightTrace::EstimationRms() const {
  double sum2 = 0.0;
  for (const double e : estimation_error) sum2 += e * e;
  return std::sqrt(sum2 / static_cast<double>(std::max<std::size_t>(estimation_error.size(), 1)));
}

const std::vector<double>& FlightTrace::Column(const std::string& name) const {
  const std::pair<const char*, const std::vector<double>*> columns[] = {
      {"t", &t}, {"ref_x_m", &ref_x}, {"ref_y_m", &ref_y}, {"ref_z_m", &ref_z}, {"est_x_m", &est_x},
      {"est_y_m", &est_y}, {"est_z_m", &est_z}, {"true_x_m", &true_x}, {"true_y_m", &true_y},
      {"true_z_m", &true_z}, {"roll_rad", &roll}, {"pitch_rad", &pitch}, {"tilt_rad", &tilt},
      {"yaw_rate_rad_s", &yaw_rate}, {"tracking_error_m", &tracking_error},
      {"estimation_error_m", &estimation_error}, {"wind_speed_m_s", &wind_speed},
      {"lio_matched", &lio_matched}, {"lio_residual_m", &lio_residual}};
  for (const auto& [column, values] : columns) {
    if (name == column) return *values;
  }
  throw std::invalid_argument("FlightTrace: no column '" + name + "'");
}

WindowStats CalcWindowStats(const FlightTrace& trace, double t0, double t1) {
  WindowStats w;
  double sum = 0, sum2 = 0, yaw = 0;
  for (std::size_t k = 0; k < trace.t.size(); ++k) {
    if (trace.t[k] < t0 || trace.t[k] > t1) continue;
    const double e = trace.tracking_error[k];
    sum += e;
    sum2 += e * e;
    yaw += trace.yaw_rate[k];
    if (e > w.max) {
      w.max = e;
      w.peak_time_s = trace.t[k];
    }
    w.errors.push_back(e);
  }
  const double n = static_cast<double>(w.errors.size());
  if (w.errors.empty()) {
    throw std::runtime_error("no sample of the flight lies in [" + std::to_string(t0) + ", " +
                             std::to_string(t1) + "] s");
  }
  w.rms = std::sqrt(sum2 / n);
  w.mean = sum / n;
  w.mean_yaw_rate = yaw / n;
  return w;
}

SimulatedFlight::SimulatedFlight(const FlightSetup& setup) : trajectory_(setup.trajectory) {
  diagrams::SimulatedVehicleParams vp;
  vp.vehicle = setup.flight.vehicle;
  vp.wind = setup.wind;
  vp.state = setup.flight.state;
  vp.imu = setup.flight.imu;
  vp.lidar_imu = setup.flight.lidar_imu;
  vp.lidar = setup.flight.lidar;
  vp.lidar_despun = setup.flight.lidar_despun;
  vp.seed = setup.seed;
  diagrams::FlightStackParams sp = setup.flight.stack;
  if (setup.scene != nullptr) {
    PrepareLioFlight(*setup.scene, setup.start_m, physics::SpinnerPlant(vp.vehicle).CalcSteadyYawRate(), &vp,
                     &sp);
  }
  systems::DiagramBuilder builder;
  vehicle_ = diagrams::AddSimulatedVehicle(&builder, vp);
  stack_ = diagrams::AddFlightStack(&builder, trajectory_, sp);
  diagrams::ConnectFlightStack(&builder, vehicle_, stack_);
  diagram_ = builder.Build();

  simulator_ = std::make_unique<systems::Simulator>(*diagram_);
  systems::Context& root = simulator_->get_mutable_context();
  systems::Context* plant = &diagram_->GetMutableSubsystemContext(*vehicle_.plant, &root);
  trim_yaw_rate_ = diagrams::SetTrimmedSpinningHover(*vehicle_.plant, plant, setup.start_m);
  root.SetTime(setup.start_time_s);
  simulator_->set_integrator(systems::MakeIntegrator(setup.integrator.name, setup.integrator.config));
  plant_context_ = plant;
  nmpc_context_ = &diagram_->GetSubsystemContext(*stack_.nmpc, root);
  estimate_context_ = &diagram_->GetSubsystemContext(stack_.estimate->get_system(), root);
  if (stack_.lio != nullptr) lio_context_ = &diagram_->GetSubsystemContext(*stack_.lio, root);
  if (stack_.onboard_map != nullptr) map_context_ = &diagram_->GetSubsystemContext(*stack_.onboard_map, root);
  source_context_ = &diagram_->GetSubsystemContext(*stack_.trajectory, root);
  if (stack_.planner != nullptr) planner_context_ = &diagram_->GetSubsystemContext(*stack_.planner, root);
  if (stack_.mission != nullptr) mission_context_ = &diagram_->GetSubsystemContext(*stack_.mission, root);
  bar_ = std::make_unique<study::ProgressBar>(setup.progress.label, setup.progress.end_time_s,
                                              setup.progress.enabled);
  if (setup.flight.replay.enabled && !setup.replay_dir.empty()) {
    std::vector<viewer::RecordSink*> sinks = setup.replay_sinks;
    viewer::ReplayManifest manifest;
    manifest.study = setup.replay_study;
    manifest.vehicle = ReplayGeometry(setup.flight.vehicle, vp.lidar);
    replay_ = std::make_unique<StackReplay>(setup.flight.replay, *diagram_, root, stack_, sinks);
    manifest.layers = replay_->Layers();
    replay_writer_ = std::make_unique<viewer::ReplayWriter>(setup.replay_dir, manifest);
    replay_->recorder().AddSink(replay_writer_.get());
  }
  simulator_->set_monitor([this](const systems::Context& c) { OnStep(c); });
  simulator_->Initialize();
  if (replay_ != nullptr) SampleReplay(root.get_time());
  wall0_ = WallNow();
}

SimulatedFlight::~SimulatedFlight() = default;

void SimulatedFlight::SampleReplay(double t) {
  const double w0 = WallNow();
  const physics::SpinnerState x = TrueState();
  const ReplayTruth truth{x.p_W, x.q_WB, x.v_W, x.w_B, x.rotor_rpm};
  replay_->Sample(t, &truth);
  replay_wall_s_ += WallNow() - w0;
}

const viewer::ReplayManifest* SimulatedFlight::replay_manifest() const { return replay_manifest_; }

void SimulatedFlight::OnStep(const systems::Context& root) {
  bar_->Update(root.get_time());
  if (replay_ != nullptr) SampleReplay(root.get_time());
  const Eigen::VectorXd& s = NmpcStatsNow();
  if (s[systems::NmpcStats::kSolves] != last_solves_) {
    last_solves_ = s[systems::NmpcStats::kSolves];
    nmpc_.t.push_back(root.get_time());
    nmpc_.status.push_back(s[systems::NmpcStats::kStatus]);
    nmpc_.iterations.push_back(s[systems::NmpcStats::kIterations]);
    nmpc_.solve_ms.push_back(s[systems::NmpcStats::kSolveMs]);
    nmpc_.failures.push_back(s[systems::NmpcStats::kFailures]);
    nmpc_.cost.push_back(s[systems::NmpcStats::kCost]);
  }
  if (lio_context_ != nullptr) {
    const Eigen::VectorXd& h = stack_.lio->get_health_output_port().Eval(*lio_context_);
    if (h[systems::estimators::kHealthFrames] != last_frames_) {
      last_frames_ = h[systems::estimators::kHealthFrames];
      lio_ms_.push_back(h[systems::estimators::kHealthWallMs]);
    }
  }
  if (map_context_ != nullptr) {
    const Eigen::VectorXd& m = stack_.onboard_map->get_status_output_port().Eval(*map_context_);
    if (m[systems::mapping::kMapFramesInserted] != last_map_frames_) {
      last_map_frames_ = m[systems::mapping::kMapFramesInserted];
      map_ms_.push_back(m[systems::mapping::kMapLastInsertMs]);
    }
  }
}

const systems::mapping::OccupancyMap* SimulatedFlight::onboard_map() const {
  return map_context_ != nullptr ? &stack_.onboard_map->map(*map_context_) : nullptr;
}

void SimulatedFlight::AdvanceTo(double t) { simulator_->AdvanceTo(t); }

void SimulatedFlight::Record() {
  const double t = simulator_->get_context().get_time();
  const physics::SpinnerState x = TrueState();
  const Eigen::VectorXd& est = stack_.estimate->Eval(*estimate_context_);
  // The reference the stack follows (the planner's, when it plans), from the source's port.
  const Eigen::Vector3d ref = stack_.trajectory->get_reference_output_port().Eval(*source_context_).head<3>();
  const Eigen::Matrix3d R = x.q_WB.normalized().toRotationMatrix();
  FlightTrace& f = trace_;
  f.t.push_back(t);
  f.ref_x.push_back(ref.x()), f.ref_y.push_back(ref.y()), f.ref_z.push_back(ref.z());
  f.est_x.push_back(est[0]), f.est_y.push_back(est[1]), f.est_z.push_back(est[2]);
  f.true_x.push_back(x.p_W.x()), f.true_y.push_back(x.p_W.y()), f.true_z.push_back(x.p_W.z());
  f.roll.push_back(std::atan2(R(2, 1), R(2, 2)));
  f.pitch.push_back(std::asin(std::clamp(-R(2, 0), -1.0, 1.0)));
  f.tilt.push_back(std::acos(std::clamp(R(2, 2), -1.0, 1.0)));
  f.yaw_rate.push_back(x.w_B.z());
  f.tracking_error.push_back((x.p_W - ref).norm());
  f.estimation_error.push_back((est.head<3>() - x.p_W).norm());
  f.wind_speed.push_back(vehicle_.wind->CalcWind(t, x.p_W).norm());
  if (lio_context_ != nullptr) {
    const Eigen::VectorXd& h = stack_.lio->get_health_output_port().Eval(*lio_context_);
    f.lio_matched.push_back(h[systems::estimators::kHealthPointsMatched]);
    f.lio_residual.push_back(h[systems::estimators::kHealthResidualRms]);
  }
  if (coverage_ != nullptr) {
    coverage_path_.push_back(x.p_W);
    if (!coverage_started_) {
      coverage_started_ = true;
      coverage_next_t_ = t + coverage_period_s_;
    } else if (t >= coverage_next_t_ - 1e-9) {
      ObserveCoverage();
      while (coverage_next_t_ <= t + 1e-9) coverage_next_t_ += coverage_period_s_;
    }
  }
}

void SimulatedFlight::EnableMapCoverage(const physics::Scene& scene, double period_s,
                                        const MapCoverageParams& params) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("SimulatedFlight::EnableMapCoverage: period_s must be finite and > 0, got " +
                                std::to_string(period_s));
  }
  coverage_.reset();
  coverage_path_.clear();
  coverage_ms_.clear();
  coverage_started_ = false;
  coverage_period_s_ = period_s;
  if (map_context_ != nullptr) coverage_ = std::make_unique<MapCoverage>(scene, params);
}

void SimulatedFlight::ObserveCoverage() {
  const double w0 = WallNow();
  coverage_->Observe(*onboard_map(), coverage_path_);
  coverage_ms_.push_back(1e3 * (WallNow() - w0));
  coverage_path_.clear();
}

std::optional<double> SimulatedFlight::map_coverage() const {
  if (coverage_ == nullptr) return std::nullopt;
  return coverage_->fraction();
}

long long SimulatedFlight::map_coverage_surface_voxels() const {
  return coverage_ != nullptr ? coverage_->surface_voxels() : 0;
}

long long SimulatedFlight::map_coverage_caught_voxels() const {
  return coverage_ != nullptr ? coverage_->caught_voxels() : 0;
}

void SimulatedFlight::FlySampled(double end_s, double sample_s, const std::function<bool()>& done) {
  const double start = simulator_->get_context().get_time();
  Record();
  for (int k = 1;; ++k) {
    const double t = std::min(k * sample_s, end_s);
    if (t > start) {
      AdvanceTo(t);
      Record();
      if (done && done()) break;
    }
    if (t >= end_s) break;
  }
}

const std::vector<double>* SimulatedFlight::plan_ms() const {
  return planner_context_ != nullptr ? &stack_.planner->plan_ms(*planner_context_) : nullptr;
}

Eigen::VectorXd SimulatedFlight::PlannerStatusNow() const {
  if (planner_context_ == nullptr) return Eigen::VectorXd();
  return stack_.planner->get_status_output_port().Eval(*planner_context_);
}

Eigen::VectorXd SimulatedFlight::MissionStatusNow() const {
  if (mission_context_ == nullptr) return Eigen::VectorXd();
  return stack_.mission->get_status_output_port().Eval(*mission_context_);
}

void SimulatedFlight::Finish() {
  if (coverage_ != nullptr && !coverage_path_.empty()) ObserveCoverage();
  if (replay_writer_ != nullptr && replay_manifest_ == nullptr) replay_manifest_ = &replay_writer_->Finish();
  bar_->Finish();
  wall_s_ = WallNow() - wall0_;
}

double SimulatedFlight::wall_s() const { return wall_s_ >= 0.0 ? wall_s_ : WallNow() - wall0_; }

LioSummary SimulatedFlight::SummarizeLio(const std::string& ply_path) const {
  LioSummary s;
  if (lio_context_ == nullptr) return s;
  const systems::estimators::LioFilter& filter = stack_.lio->filter(*lio_context_);
  s.map_points = static_cast<double>(filter.map().size());
  s.map_bytes = static_cast<double>(filter.map().memory_bytes());
  s.frames = static_cast<double>(filter.frames_processed());
  s.skipped = static_cast<double>(filter.frames_skipped());
  if (!ply_path.empty()) filter.map().WritePly(ply_path);
  filter.map().CopyPoints(&s.map);
  return s;
}

physics::SpinnerState SimulatedFlight::TrueState() const {
  return vehicle_.plant->GetSpinnerState(*plant_context_);
}

const Eigen::VectorXd& SimulatedFlight::NmpcStatsNow() const {
  return stack_.nmpc->get_stats_output_port().Eval(*nmpc_context_);
}

double SimulatedFlight::nmpc_failures() const { return NmpcStatsNow()[systems::NmpcStats::kFailures]; }
double SimulatedFlight::nmpc_solves() const { return NmpcStatsNow()[systems::NmpcStats::kSolves]; }
long long SimulatedFlight::integrator_steps() const { return simulator_->get_integrator().statistics().steps; }

const systems::Context& SimulatedFlight::context_of(const systems::System& subsystem) const {
  return diagram_->GetSubsystemContext(subsystem, simulator_->get_context());
}

}  // namespace spinner::examples
