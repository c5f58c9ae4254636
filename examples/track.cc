// spinner-track: the paper's trajectory-tracking experiment (Sec. IV-B, Figs. 6-7). SPINNER
// flies the lemniscate (6.0 m in x, 3.0 m in y, 0.6 m in z, peak speed 2.0 m/s) under NMPC +
// INDI, three trials; the paper measured RMS position errors of 0.15, 0.16 and 0.13 m.
//
//   [Lemniscate] -> [TrajectorySource] -> [Nmpc] -> [Indi] --rpm_cmd--> [SpinnerPlant] <- [WindField]
//                                            ^         ^ gyro, rpm_meas      |
//                                            +-- [StateSensor] <-- state ----+--> [Imu], [RpmSensor]
//
// The plant is the full one (30 mm plates, rotor drag, inflow, gyroscopics, motor lag): the
// controller's model (Eqs. 2-6) is mismatched on purpose. The controller sees the true state
// through StateSensor's noise (the stand-in for the estimator), the FCU IMU's gyro and the
// ESCs' late, noisy rpm telemetry. Each trial has its own seed (sensor noise, and a start
// offset drawn from N(0, initial_offset_m^2) per axis from which the vehicle first settles).
//
// The error is Eq. 15: e_t = sqrt(mean |p - p_ref|^2) over the lemniscate's constant-speed
// part [t1, t2] (the ramps are excluded), from the plant's true position every sample; the
// maximum is Eq. 16 over the same interval. The ablation flies trial 1's seed again with the
// NMPC driving the motors directly (no INDI).
//
// results.json: rms_error_m [3], max_error_m [3], paper_rms_error_m, nmpc_solve_ms {median,
// p99, max}, nmpc_failures, mean_yaw_rate_rad_s, ablation {nmpc_only, nmpc_indi}, and details.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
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
#include "spinner/study/progress_bar.h"
#include "spinner/study/results.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/planning/lemniscate.h"
#include "spinner/systems/sensors/noise.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using study::Config;
using study::Positive;
using physics::SpinnerParams;

constexpr const char* kStudyYaml = R"(study:
  trials: 3
  paper_rms_error_m: [0.15, 0.16, 0.13]  # the paper's three trials (Fig. 7)
  centre_m: [0.0, 0.0, 1.2]
  extents_m: [6.0, 3.0, 0.6]             # full widths along x, y, z
  peak_speed_m_s: 2.0
  laps: 2
  ramp_time_s: 3.0                       # speed ramps at both ends (excluded from the error)
  settle_s: 2.0                          # hover at the start point before the lemniscate
  initial_offset_m: 0.1                  # 1 sigma per axis of the start offset
  integrator: rk4
  step_s: 0.001
  ablation: true                         # also fly trial 1 without INDI
)";

const study::StudySpec& Spec() {
  static const study::StudySpec spec{
      "track",
      "Lemniscate tracking at 2.0 m/s peak (paper Sec. IV-B): three trials of NMPC + INDI on "
      "the full plant with sensor noise; RMS and maximum position errors (Eqs. 15-16), NMPC "
      "solve times, and an ablation without INDI.",
      std::string(physics::DefaultSpinnerYaml()) + kStudyYaml + std::string(examples::FlightConfigYaml())};
  return spec;
}

Eigen::Vector3d Vec3(const study::Config& c, const std::string& key) {
  const std::vector<double> v = c.GetDoubles(key);
  if (v.size() != 3) c.ThrowInvalid(key, "needs 3 values");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

struct StudyConfig {
  int trials = 3;
  std::vector<double> paper;
  systems::planning::LemniscateParams lemniscate;
  double offset_m = 0.1, step_s = 1e-3;
  std::string integrator;
  bool ablation = true;
  diagrams::FlightStackParams stack;
  systems::StateSensorParams state;
};

StudyConfig Read(const study::Config& c, const SpinnerParams& vehicle) {
  StudyConfig s;
  s.trials = static_cast<int>(c.GetDouble("study.trials"));
  if (s.trials < 1 || s.trials != c.GetDouble("study.trials"))
    c.ThrowInvalid("study.trials", "must be a positive whole number");
  s.paper = c.GetDoubles("study.paper_rms_error_m");
  s.lemniscate.centre_m = Vec3(c, "study.centre_m");
  s.lemniscate.extents_m = Vec3(c, "study.extents_m");
  s.lemniscate.peak_speed_m_s = study::Positive(c, "study.peak_speed_m_s");
  const double laps = c.GetDouble("study.laps");
  if (!(laps >= 1.0) || laps != std::floor(laps)) c.ThrowInvalid("study.laps", "must be a whole number >= 1");
  s.lemniscate.laps = static_cast<int>(laps);
  s.lemniscate.ramp_time_s = study::Positive(c, "study.ramp_time_s");
  s.lemniscate.start_time_s = c.GetDouble("study.settle_s");
  if (!(s.lemniscate.start_time_s >= 0.0)) c.ThrowInvalid("study.settle_s", "must be >= 0");
  s.offset_m = c.GetDouble("study.initial_offset_m");
  if (!(s.offset_m >= 0.0)) c.ThrowInvalid("study.initial_offset_m", "must be >= 0");
  s.integrator = c.GetString("study.integrator");
  s.step_s = study::Positive(c, "study.step_s");
  s.ablation = c.GetBool("study.ablation");
  s.stack = examples::LoadFlightStackParams(c, vehicle);
  s.state = examples::LoadStateSensorParams(c);
  try {
    systems::planning::ValidateLemniscateParams(s.lemniscate);
  } catch (const std::invalid_argument& e) {
    c.ThrowInvalid("study", e.what());
  }
  return s;
}

struct Flight {
  std::vector<double> t, error;            // every NMPC period, whole flight
  std::vector<Eigen::Vector3d> p, p_ref;
  std::vector<double> yaw_rate, solve_ms, iterations;  // one per NMPC update
  std::vector<double> failure_status;      // NlpStatus (or -1) of each failed update
  double rms = 0, max = 0, mean_yaw_rate = 0, failures = 0, wall_s = 0;
  double estimation_rms = 0;               // |p_est - p_true|, whole flight (the state feed's error)
  std::vector<double> window_errors;       // samples in [t1, t2]
};

Flight Fly(const SpinnerParams& vehicle, const StudyConfig& s, std::uint64_t seed, bool use_indi,
           const physics::Scene* lio_scene, const std::string& label, bool progress) {
  auto lemniscate = std::make_shared<systems::planning::Lemniscate>(s.lemniscate);
  const double spin = physics::SpinnerPlant(vehicle).CalcSteadyYawRate();
  const std::uint64_t key = systems::StreamKey(seed, 0x7a11);
  Eigen::Vector3d offset;
  for (int i = 0; i < 3; ++i)
    offset[i] = s.offset_m * systems::GaussianFromBits(systems::RandomBits(key, static_cast<std::uint64_t>(i)));
  const Eigen::Vector3d p0 = lemniscate->Eval(0.0).position + offset;
  systems::DiagramBuilder builder;
  diagrams::SimulatedVehicleParams vp;
  vp.vehicle = vehicle;
  vp.state = s.state;
  vp.seed = seed;
  diagrams::FlightStackParams sp = s.stack;
  sp.use_indi = use_indi;
  if (lio_scene != nullptr) examples::PrepareLioFlight(*lio_scene, p0, spin, &vp, &sp);
  const diagrams::SimulatedVehicle v = diagrams::AddSimulatedVehicle(&builder, vp);
  const diagrams::FlightStack stack = diagrams::AddFlightStack(&builder, lemniscate, sp);
  diagrams::ConnectFlightStack(&builder, v, stack);
  auto diagram = builder.Build();

  systems::Simulator sim(*diagram);
  physics::SpinnerState s0;
  s0.p_W = p0;
  s0.w_B = Eigen::Vector3d(0.0, 0.0, spin);
  s0.rotor_rpm = v.plant->CalcHoverTrimRpm(spin);
  v.plant->SetSpinnerState(&diagram->GetMutableSubsystemContext(*v.plant, &sim.get_mutable_context()),
                           s0);
  systems::IntegratorConfig config;
  config.step = s.step_s;
  sim.set_integrator(systems::MakeIntegrator(s.integrator, config));
  sim.Initialize();

  const double t1 = lemniscate->constant_rate_start_time_s();
  const double t2 = lemniscate->constant_rate_end_time_s();
  const double end = lemniscate->end_time() + 1.0;
  const double dt = 1.0 / sp.nmpc.rate_hz;
  const auto& plant_context = diagram->GetSubsystemContext(*v.plant, sim.get_context());
  const auto& nmpc_context = diagram->GetSubsystemContext(*stack.nmpc, sim.get_context());
  study::ProgressBar bar(label, end, progress);
  Flight f;
  double solves = 0, sum2 = 0, yaw_sum = 0, est_sum2 = 0;
  const systems::Context& estimate_context = diagram->GetSubsystemContext(stack.estimate->get_system(), sim.get_context());
  int n = 0;
  const auto wall0 = std::chrono::steady_clock::now();
  const int steps = static_cast<int>(std::floor(end / dt));
  for (int k = 1; k <= steps; ++k) {
    // Just after each NMPC update (at start_offset + k dt), so each solve is seen once.
    const double t = sp.nmpc.start_offset_s + k * dt - 0.25 * dt;
    sim.AdvanceTo(t);
    bar.Update(t);
    const physics::SpinnerState x = v.plant->GetSpinnerState(plant_context);
    const Eigen::Vector3d ref = lemniscate->Eval(t).position;
    const double e = (x.p_W - ref).norm();
    f.t.push_back(t);
    f.p.push_back(x.p_W);
    f.p_ref.push_back(ref);
    f.error.push_back(e);
    f.yaw_rate.push_back(x.w_B.z());
    const Eigen::VectorXd& est = stack.estimate->Eval(estimate_context);
    est_sum2 += (vehicle::BodyState::Position(est) - x.p_W).squaredNorm();
    const Eigen::VectorXd& stats = stack.nmpc->get_stats_output_port().Eval(nmpc_context);
    if (stats[systems::NmpcStats::kSolves] > solves) {
      solves = stats[systems::NmpcStats::kSolves];
      f.solve_ms.push_back(stats[systems::NmpcStats::kSolveMs]);
      f.iterations.push_back(stats[systems::NmpcStats::kIterations]);
    }
    if (stats[systems::NmpcStats::kFailures] > f.failures)
      f.failure_status.push_back(stats[systems::NmpcStats::kStatus]);
    f.failures = stats[systems::NmpcStats::kFailures];
    if (t >= t1 && t <= t2) {
      sum2 += e * e;
      yaw_sum += x.w_B.z();
      ++n;
      f.max = std::max(f.max, e);
      f.window_errors.push_back(e);
    }
  }
  bar.Finish();
  f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (n == 0) throw std::runtime_error("track: the evaluation window [t1, t2] is empty");
  f.rms = std::sqrt(sum2 / n);
  f.estimation_rms = std::sqrt(est_sum2 / static_cast<double>(f.t.size()));
  f.mean_yaw_rate = yaw_sum / n;
  return f;
}

int Run(const study::StudyOptions& options) {
  const study::Config& config = options.config();
  const SpinnerParams vehicle = physics::LoadSpinnerParams(config.Sub("spinner"));
  const StudyConfig s = Read(config, vehicle);
  const bool progress = !options.quiet();
  const auto wall0 = std::chrono::steady_clock::now();
  // With estimator = lio the lemniscate is flown in lio_scene (the garage's aisle by default).
  const bool lio = s.stack.estimator == diagrams::FlightStackParams::Estimator::kLio;
  physics::Scene lio_scene;
  if (lio) lio_scene = examples::LoadLioScene(config);
  const physics::Scene* scene = lio ? &lio_scene : nullptr;

  std::vector<Flight> flights;
  for (int i = 0; i < s.trials; ++i) {
    flights.push_back(Fly(vehicle, s, options.seed() * 1000 + static_cast<std::uint64_t>(i), s.stack.use_indi,
                          scene, "trial " + std::to_string(i + 1), progress));
  }
  Flight direct;
  if (s.ablation) direct = Fly(vehicle, s, options.seed() * 1000, false, scene, "nmpc only", progress);

  study::Results results;
  std::vector<double> rms, max, all_ms, all_iterations;
  double failures = 0, yaw = 0;
  for (const Flight& f : flights) {
    rms.push_back(f.rms);
    max.push_back(f.max);
    failures += f.failures;
    yaw += f.mean_yaw_rate / static_cast<double>(flights.size());
    all_ms.insert(all_ms.end(), f.solve_ms.begin(), f.solve_ms.end());
    all_iterations.insert(all_iterations.end(), f.iterations.begin(), f.iterations.end());
  }
  results.Set("rms_error_m", rms);
  results.Set("estimator", lio ? "lio" : "state_sensor");
  {
    std::vector<double> est;
    for (const Flight& f : flights) est.push_back(f.estimation_rms);
    results.Set("estimation_rmse_m", est);
  }
  results.Set("max_error_m", max);
  results.Set("paper_rms_error_m", s.paper);
  study::SetSolveTimeStats(&results, "nmpc", all_ms, 1e3 / s.stack.nmpc.rate_hz);
  results.Set("nmpc_failures", failures);
  results.Set("nmpc_iterations.median", study::Percentile(all_iterations, 0.5));
  results.Set("nmpc_iterations.max", study::Percentile(all_iterations, 1.0));
  std::vector<double> statuses;
  for (const Flight& f : flights) statuses.insert(statuses.end(), f.failure_status.begin(), f.failure_status.end());
  results.Set("nmpc_failure_status", statuses);

  results.Set("mean_yaw_rate_rad_s", yaw);
  if (s.ablation) {
    results.Set("ablation.nmpc_only", direct.rms);
    results.Set("ablation.nmpc_indi", flights.front().rms);
    results.Set("ablation.nmpc_only_max_error_m", direct.max);
    results.Set("ablation.nmpc_only_failures", direct.failures);
  }
  const systems::planning::Lemniscate lemniscate(s.lemniscate);
  results.Set("evaluation_window_s", std::vector<double>{lemniscate.constant_rate_start_time_s(),
                                                         lemniscate.constant_rate_end_time_s()});
  results.Set("lap_period_s", lemniscate.lap_period_s());
  std::vector<double> walls;
  for (const Flight& f : flights) walls.push_back(f.wall_s);
  results.Set("flight_wall_s", walls);

  // --- CSV and figures --------------------------------------------------------------------------
  {
    std::vector<std::string> columns{"t", "ref_x_m", "ref_y_m", "ref_z_m"};
    for (size_t i = 0; i < flights.size(); ++i) {
      const std::string k = std::to_string(i + 1);
      for (const char* c : {"_x_m", "_y_m", "_z_m"}) columns.push_back("trial" + k + c);
      columns.push_back("error_" + k + "_m");
      columns.push_back("yaw_rate_" + k + "_rad_s");
    }
    if (s.ablation) columns.push_back("error_nmpc_only_m");
    study::CsvWriter csv(options.out_dir() / "track.csv", columns);
    const Flight& f0 = flights.front();
    for (size_t k = 0; k < f0.t.size(); ++k) {
      std::vector<double> row{f0.t[k], f0.p_ref[k].x(), f0.p_ref[k].y(), f0.p_ref[k].z()};
      for (const Flight& f : flights) {
        const bool ok = k < f.t.size();
        for (int a = 0; a < 3; ++a) row.push_back(ok ? f.p[k][a] : NAN);
        row.push_back(ok ? f.error[k] : NAN);
        row.push_back(ok ? f.yaw_rate[k] : NAN);
      }
      if (s.ablation) row.push_back(k < direct.error.size() ? direct.error[k] : NAN);
      csv.AddRow(row);
    }
    csv.Close();
  }
  {
    std::vector<std::string> columns;
    size_t rows = 0;
    for (size_t i = 0; i < flights.size(); ++i) {
      columns.push_back("trial_" + std::to_string(i + 1) + "_error_m");
      rows = std::max(rows, flights[i].window_errors.size());
    }
    study::CsvWriter csv(options.out_dir() / "errors.csv", columns);
    for (size_t k = 0; k < rows; ++k) {
      std::vector<double> row;
      for (const Flight& f : flights) row.push_back(k < f.window_errors.size() ? f.window_errors[k] : NAN);
      csv.AddRow(row);
    }
    csv.Close();
  }
  study::FigureSpec paths;
  paths.file = "paths.png";
  paths.csv = "track.csv";
  paths.kind = "xy";
  paths.x = "";
  paths.y = {"ref_x_m", "ref_y_m"};
  for (size_t i = 0; i < flights.size(); ++i) {
    paths.y.push_back("trial" + std::to_string(i + 1) + "_x_m");
    paths.y.push_back("trial" + std::to_string(i + 1) + "_y_m");
  }
  paths.title = "Lemniscate: reference and flown paths (top view)";
  results.AddFigure(paths);
  study::FigureSpec violins;
  violins.file = "errors.png";
  violins.csv = "errors.csv";
  violins.kind = "violin";
  for (size_t i = 0; i < flights.size(); ++i) violins.y.push_back("trial_" + std::to_string(i + 1) + "_error_m");
  violins.title = "Position error per trial over [t1, t2] (white: mean; bar: +/- 1 std)";
  violins.ylabel = "error [m]";
  results.AddFigure(violins);
  study::FigureSpec error;
  error.file = "error.png";
  error.csv = "track.csv";
  for (size_t i = 0; i < flights.size(); ++i) error.y.push_back("error_" + std::to_string(i + 1) + "_m");
  if (s.ablation) error.y.push_back("error_nmpc_only_m");
  error.title = "Position error |p - p_ref| (trials with INDI; and the NMPC alone)";
  error.ylabel = "error [m]";
  results.AddFigure(error);
  study::FigureSpec altitude;
  altitude.file = "altitude.png";
  altitude.csv = "track.csv";
  altitude.y = {"ref_z_m"};
  for (size_t i = 0; i < flights.size(); ++i) altitude.y.push_back("trial" + std::to_string(i + 1) + "_z_m");
  altitude.title = "Altitude: reference and flown";
  altitude.ylabel = "z [m]";
  results.AddFigure(altitude);
  study::FigureSpec yaw_rate;
  yaw_rate.file = "yaw_rate.png";
  yaw_rate.csv = "track.csv";
  for (size_t i = 0; i < flights.size(); ++i) yaw_rate.y.push_back("yaw_rate_" + std::to_string(i + 1) + "_rad_s");
  yaw_rate.title = "Yaw rate while tracking";
  yaw_rate.ylabel = "yaw rate [rad/s]";
  results.AddFigure(yaw_rate);

  results.Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());
  results.Write(options.out_dir(), options.name(), options.seed());
  if (!options.quiet()) {
    for (size_t i = 0; i < flights.size(); ++i) {
      std::printf("track: trial %zu RMS %.3f m (paper %.2f), max %.3f m, failures %.0f\n", i + 1,
                  flights[i].rms, i < s.paper.size() ? s.paper[i] : NAN, flights[i].max,
                  flights[i].failures);
    }
    std::printf("track: NMPC solve median %.2f ms, p99 %.2f ms, max %.2f ms over %zu solves\n",
                study::Percentile(all_ms, 0.5), study::Percentile(all_ms, 0.99), study::Percentile(all_ms, 1.0),
                all_ms.size());
    if (s.ablation) std::printf("track: ablation RMS NMPC only %.3f m vs NMPC + INDI %.3f m\n", direct.rms, flights.front().rms);
  }
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, spinner::Spec(), spinner::Run);
}
