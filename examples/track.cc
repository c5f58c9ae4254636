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
// p99, max}, nmpc_failures (fallbacks at the NMPC's time limit), nmpc_over_period (solves
// longer than one control period), mean_yaw_rate_rad_s, ablation {nmpc_only, nmpc_indi}, and
// details.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "examples/support/execution_results.h"
#include "examples/support/flight_config.h"
#include "examples/support/simulated_flight.h"
#include "examples/support/spinner_config.h"
#include "spinner/study/csv_table.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/planning/lemniscate.h"
#include "spinner/systems/sensors/noise.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;
using systems::planning::Lemniscate;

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
  # Trial 1 again with the NMPC's result published this long after its trigger (a constant
  # latency in virtual time: diagrams/execution_group.h), without and with the NMPC's latency
  # compensation (it plans from the state predicted to when its plan takes effect). [] : none.
  latency_sweep_ms: [0.0, 5.0, 10.0, 20.0]
)";

const study::StudySpec kSpec{
    "track",
    "Lemniscate tracking at 2.0 m/s peak (paper Sec. IV-B): three trials of NMPC + INDI on the full plant with "
    "sensor noise; RMS and maximum position errors (Eqs. 15-16), NMPC solve times, and an ablation without INDI.",
    std::string(physics::DefaultSpinnerYaml()) + kStudyYaml + std::string(examples::FlightConfigYaml())};

struct TrackConfig {
  examples::FlightParams flight;
  int trials = 0;
  std::vector<double> paper;
  systems::planning::LemniscateParams lemniscate;
  double offset_m = 0;
  examples::IntegratorChoice integrator;
  bool ablation = true;
  std::vector<double> latency_sweep_ms;

  void Serialize(study::Archive* a) {
    flight.Serialize(a);
    study::Archive s = a->Sub("study");
    s.Visit("trials", &trials, Between(1, 100));
    s.Visit("paper_rms_error_m", &paper, NonNegative(10.0), study::Lengths(0, 100));
    s.Visit("centre_m", &lemniscate.centre_m, Between(-1e4, 1e4));
    s.Visit("extents_m", &lemniscate.extents_m, NonNegative(1e3));
    s.Visit("peak_speed_m_s", &lemniscate.peak_speed_m_s, Positive(50.0));
    s.Visit("laps", &lemniscate.laps, Between(1, 1000));
    s.Visit("ramp_time_s", &lemniscate.ramp_time_s, Positive(100.0));
    s.Visit("settle_s", &lemniscate.start_time_s, NonNegative(100.0));
    s.RequireValid({"extents_m", "peak_speed_m_s", "laps", "ramp_time_s"}, "the lemniscate's own check",
                   [&] { systems::planning::ValidateLemniscateParams(lemniscate); });
    s.Visit("initial_offset_m", &offset_m, NonNegative(1.0));
    integrator.Serialize(&s);  // integrator, step_s
    s.Visit("ablation", &ablation);
    s.Visit("latency_sweep_ms", &latency_sweep_ms, NonNegative(100.0), study::Lengths(0, 20));
  }
};

struct Trial {
  examples::FlightTrace trace;
  examples::NmpcLog nmpc;
  examples::WindowStats window{};  // over [t1, t2]
  double failures = 0, wall_s = 0;
  std::vector<systems::AsyncGroupStats> groups;  // the execution groups' (none: all synchronous)
};

Trial Fly(const TrackConfig& c, std::uint64_t seed, bool use_indi, const physics::Scene* lio_scene,
          const std::string& label, bool progress, const diagrams::FlightStackParams* stack = nullptr,
          const std::filesystem::path& replay_dir = {}) {
  auto lemniscate = std::make_shared<Lemniscate>(c.lemniscate);
  const std::uint64_t key = systems::StreamKey(seed, 0x7a11);
  Eigen::Vector3d offset;
  for (int i = 0; i < 3; ++i) {
    offset[i] = c.offset_m * systems::GaussianFromBits(systems::RandomBits(key, static_cast<std::uint64_t>(i)));
  }
  examples::FlightSetup setup{c.flight, lemniscate, lemniscate->Eval(0.0).position + offset, seed};
  if (stack != nullptr) setup.flight.stack = *stack;
  setup.flight.stack.use_indi = use_indi;
  setup.scene = lio_scene;
  setup.integrator = c.integrator;
  setup.progress = {label, lemniscate->end_time() + 1.0, progress};
  setup.replay_dir = replay_dir;
  setup.replay_study = "track";
  examples::SimulatedFlight flight(setup);

  // Just after each NMPC update (at start_offset + k dt), once per period.
  const systems::NmpcParams& nmpc = c.flight.stack.nmpc;
  const double dt = 1.0 / nmpc.rate_hz;
  const int steps = static_cast<int>(std::floor(setup.progress.end_time_s / dt));
  for (int k = 1; k <= steps; ++k) {
    flight.AdvanceTo(nmpc.start_offset_s + k * dt - 0.25 * dt);
    flight.Record();
  }
  flight.Finish();

  const examples::WindowStats window = examples::CalcWindowStats(
      flight.trace(), lemniscate->constant_rate_start_time_s(), lemniscate->constant_rate_end_time_s());
  return {flight.trace(), flight.nmpc(), window, flight.nmpc_failures(), flight.wall_s(),
          flight.simulator().GetAsyncStats()};
}

std::string TrialKey(size_t i) { return std::to_string(i + 1); }

void Run(const study::StudyOptions& options, const TrackConfig& c, study::Results* results) {
  const bool progress = !options.quiet();
  const auto wall0 = std::chrono::steady_clock::now();
  // With estimator = lio the lemniscate is flown in lio_scene (the garage's aisle by default).
  const std::unique_ptr<physics::Scene> lio_scene = examples::LoadLioSceneIfNeeded(c.flight, options.config());
  const physics::Scene* scene = lio_scene.get();

  std::vector<Trial> trials;
  for (int i = 0; i < c.trials; ++i) {
    // replay/: trial 1's flight.
    trials.push_back(Fly(c, options.seed() * 1000 + static_cast<std::uint64_t>(i), c.flight.stack.use_indi, scene,
                         "trial " + TrialKey(static_cast<size_t>(i)), progress, nullptr,
                         i == 0 ? options.out_dir() / "replay" : std::filesystem::path()));
  }
  Trial direct;
  if (c.ablation) direct = Fly(c, options.seed() * 1000, false, scene, "nmpc only", progress);
  // The latency sweep: trial 1's seed, the NMPC in an execution group with a constant latency.
  struct LatencyCell {
    double latency_ms;
    bool compensated;
    Trial trial;
  };
  std::vector<LatencyCell> sweep;
  for (double ms : c.latency_sweep_ms) {
    for (bool compensated : {false, true}) {
      if (compensated && ms == 0.0) continue;  // nothing to compensate
      diagrams::FlightStackParams stack = c.flight.stack;
      stack.nmpc_group.name = "nmpc";
      stack.nmpc_group.latency = systems::LatencyModel::Constant(1e-3 * ms);
      stack.nmpc.latency_compensation_s = compensated ? 1e-3 * ms : 0.0;
      char label[64];
      std::snprintf(label, sizeof label, "latency %.0f ms%s", ms, compensated ? " comp." : "");
      sweep.push_back({ms, compensated,
                       Fly(c, options.seed() * 1000, c.flight.stack.use_indi, scene, label, progress, &stack)});
    }
  }

  // --- results.json ---------------------------------------------------------------------------
  std::vector<double> rms, max, estimation, walls, iterations;
  examples::NmpcLog nmpc;
  double failures = 0, yaw = 0;
  for (const Trial& f : trials) {
    rms.push_back(f.window.rms);
    max.push_back(f.window.max);
    estimation.push_back(f.trace.EstimationRms());  // the state feed's error
    walls.push_back(f.wall_s);
    failures += f.failures;
    yaw += f.window.mean_yaw_rate / static_cast<double>(trials.size());
    nmpc.Append(f.nmpc);
  }
  results->Set("rms_error_m", rms);
  results->Set("estimator", c.flight.estimator_name());
  results->Set("estimation_rmse_m", estimation);
  results->Set("max_error_m", max);
  results->Set("paper_rms_error_m", c.paper);
  study::SetSolveTimeStats(results, "nmpc", nmpc.solve_ms, 1e3 / c.flight.stack.nmpc.rate_hz);
  results->Set("nmpc_failures", failures);
  results->Set("nmpc_iterations.median", study::Percentile(nmpc.iterations, 0.5));
  results->Set("nmpc_iterations.max", study::Percentile(nmpc.iterations, 1.0));
  results->Set("nmpc_failure_status", nmpc.FailureStatuses());
  results->Set("mean_yaw_rate_rad_s", yaw);
  examples::SetExecutionGroupResults(results, "execution", trials.front().groups);  // trial 1's
  if (c.ablation) {
    results->Set("ablation.nmpc_only", direct.window.rms);
    results->Set("ablation.nmpc_indi", rms.front());
    results->Set("ablation.nmpc_only_max_error_m", direct.window.max);
    results->Set("ablation.nmpc_only_failures", direct.failures);
  }
  if (!sweep.empty()) {
    std::vector<double> latencies, plain, compensated;
    for (const LatencyCell& cell : sweep) {
      if (!cell.compensated) latencies.push_back(cell.latency_ms);
      (cell.compensated ? compensated : plain).push_back(cell.trial.window.rms);
      if (cell.latency_ms == 0.0) compensated.push_back(cell.trial.window.rms);  // L = 0: the same flight
    }
    results->Set("latency_sweep.latency_ms", latencies);
    results->Set("latency_sweep.rms_error_m", plain);
    results->Set("latency_sweep.rms_error_compensated_m", compensated);
    std::vector<double> sweep_failures;
    for (const LatencyCell& cell : sweep) sweep_failures.push_back(cell.trial.failures);
    results->Set("latency_sweep.nmpc_failures", sweep_failures);
    study::CsvTable table;
    table.Add("latency_ms", latencies);
    table.Add("rms_error_m", plain);
    table.Add("rms_error_compensated_m", compensated);
    table.Write(options.out_dir() / "latency.csv");
    results->AddFigure({"latency.png", "latency.csv", "latency_ms", {"rms_error_m", "rms_error_compensated_m"},
                        "Tracking RMS against the NMPC's latency (trial 1), without and with compensation",
                        "NMPC latency [ms]", "RMS error [m]"});
  }
  const Lemniscate lemniscate(c.lemniscate);
  results->Set("evaluation_window_s",
               std::vector<double>{lemniscate.constant_rate_start_time_s(), lemniscate.constant_rate_end_time_s()});
  results->Set("lap_period_s", lemniscate.lap_period_s());
  results->Set("flight_wall_s", walls);

  // --- CSV and figures --------------------------------------------------------------------------
  study::CsvTable track, errors;
  const examples::FlightTrace& first = trials.front().trace;
  track.Add("t", first.t);
  track.Add("ref_x_m", first.ref_x);
  track.Add("ref_y_m", first.ref_y);
  track.Add("ref_z_m", first.ref_z);
  std::vector<std::string> paths{"ref_x_m", "ref_y_m"}, altitude{"ref_z_m"}, error, yaw_rate, violins;
  for (size_t i = 0; i < trials.size(); ++i) {
    const std::string k = TrialKey(i);
    const examples::FlightTrace& f = trials[i].trace;
    track.Add("trial" + k + "_x_m", f.true_x);
    track.Add("trial" + k + "_y_m", f.true_y);
    track.Add("trial" + k + "_z_m", f.true_z);
    track.Add("error_" + k + "_m", f.tracking_error);
    track.Add("yaw_rate_" + k + "_rad_s", f.yaw_rate);
    errors.Add("trial_" + k + "_error_m", trials[i].window.errors);
    paths.insert(paths.end(), {"trial" + k + "_x_m", "trial" + k + "_y_m"});
    altitude.push_back("trial" + k + "_z_m");
    error.push_back("error_" + k + "_m");
    yaw_rate.push_back("yaw_rate_" + k + "_rad_s");
    violins.push_back("trial_" + k + "_error_m");
  }
  if (c.ablation) {
    track.Add("error_nmpc_only_m", direct.trace.tracking_error);
    error.push_back("error_nmpc_only_m");
  }
  track.Write(options.out_dir() / "track.csv");
  errors.Write(options.out_dir() / "errors.csv");
  results->AddFigure({"paths.png", "track.csv", "", paths, "Lemniscate: reference and flown paths (top view)",
                      "", "", false, false, "xy"});
  results->AddFigure({"errors.png", "errors.csv", "t", violins,
                      "Position error per trial over [t1, t2] (white: mean; bar: +/- 1 std)", "", "error [m]",
                      false, false, "violin"});
  results->AddFigure({"error.png", "track.csv", "t", error,
                      "Position error |p - p_ref| (trials with INDI; and the NMPC alone)", "", "error [m]"});
  results->AddFigure({"altitude.png", "track.csv", "t", altitude, "Altitude: reference and flown", "", "z [m]"});
  results->AddFigure({"yaw_rate.png", "track.csv", "t", yaw_rate, "Yaw rate while tracking", "", "yaw rate [rad/s]"});
  results->Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());

  if (options.quiet()) return;
  for (size_t i = 0; i < trials.size(); ++i) {
    std::printf("track: trial %zu RMS %.3f m (paper %.2f), max %.3f m, failures %.0f\n", i + 1, rms[i],
                i < c.paper.size() ? c.paper[i] : NAN, max[i], trials[i].failures);
  }
  const std::vector<double>& ms = nmpc.solve_ms;
  std::printf("track: NMPC solve median %.2f ms, p99 %.2f ms, max %.2f ms over %zu solves\n",
              study::Percentile(ms, 0.5), study::Percentile(ms, 0.99), study::Percentile(ms, 1.0), ms.size());
  if (c.ablation) {
    std::printf("track: ablation RMS NMPC only %.3f m vs NMPC + INDI %.3f m\n", direct.window.rms, rms[0]);
  }
  for (const LatencyCell& cell : sweep) {
    std::printf("track: NMPC latency %4.1f ms%s: RMS %.3f m, max %.3f m\n", cell.latency_ms,
                cell.compensated ? ", compensated" : "             ", cell.trial.window.rms, cell.trial.window.max);
  }
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
