// spinner-gust: the anti-disturbance study (paper Sec. V, "Anti-Disturbance
// Performance"; issue 6). SPINNER hovers 1.0 m high, 1.2 m in front of a fan
// whose jet is 4.8 m/s at the vehicle; the fan is switched on after 5 s. The
// paper measured a maximum deviation of about 0.31 m, a mean of 0.12 m, and a
// return to the hover point within 12 s.
//
//             +-> [WindField: fan jet (+ Dryden, off by default)] --wind--+
//             |                                                         v
//   rpm_cmd -> [SpinnerPlant] --> [Imu, RpmSensor, StateSensor] --> [FlightStack:
//      ^                                                              HoverTrajectory -> NMPC -> INDI]
//      +------------------------------------------------------------------+
//   (diagrams/spinner: AddSimulatedVehicle + AddFlightStack + ConnectFlightStack)
//
// The fan sits at hover_position - fan_distance_m x_W, at the hover height, and
// blows along +x_W (physics/wind_field.h: a round turbulent jet, centreline
// speed U_c(fan_distance_m) = gust_speed_m_s exactly at the hover point). It is
// switched on at gust_on_s and reaches full speed rise_time_s later (a C^1
// smoothstep: the fan spinning up). Assumed, not from the paper: the fan's
// diameter (0.5 m, an industrial floor fan) and its rise time (0.5 s).
//
// Two flights with the same seed (same sensor noise): with the fan, and in
// still air. Each starts from a trimmed spinning hover at the hover point (the
// plant's quasi-static steady yaw rate, rotors at its trim speeds) and is flown
// by the flight stack on the StateSensor's output (truth + estimator-like
// noise), with INDI on the IMU's gyro and the RPM sensor. Fixed-step RK4 at
// 1 ms by default.
//
// Deviation d(t) = |p(t) - p_hover| (3-D, the plant's true position).
// results.json: max_deviation_m and mean_deviation_m (over the gust interval
// [gust_on_s, duration_s]), recovery_time_s (from gust onset until d stays
// below recovery_threshold_m for the rest of the flight -- and for at least
// recovery_hold_s before the end; otherwise `recovered` is false and the time
// is the flight's remaining duration), the paper's figures, still_air {max,
// mean deviation over the same interval without wind}, nmpc_failures (both
// flights), nmpc_solve_ms {median, p99, max} (both flights), mean_yaw_rate_rad_s
// (gusted flight, gust interval), wall_s.
//
// NMPC: 100 Hz, as spinner-track. Its time limit (nmpc.max_solve_time_s, wall clock per
// solve) is 0.5 s here: in virtual time a slow solve delays nothing, so the study does not let
// the machine's load turn slow solves into fallbacks; how many solves exceeded the real-time
// budget of one period is reported (nmpc_over_budget), and bench_nmpc measures the solve
// times on their own (median 3.6 ms, p99 5.0 ms on the lemniscate).
//
// Clock: the state sensor takes its first sample at t = 0, and an NMPC update due at the
// same time would read its output before that sample (zeros: not an attitude, a failure),
// so the NMPC's first solve is one sensor period later (NmpcParams::start_offset_s).
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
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
#include "spinner/study/progress_bar.h"
#include "spinner/study/results.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/physics/wind_field.h"
#include "spinner/systems/planning/hover_trajectory.h"

namespace spinner {
namespace {

using study::Config;
using study::Positive;
using study::Vector3;
using physics::SpinnerParams;
using physics::SpinnerPlant;

constexpr const char* kStudyYaml = R"(study:
  hover_position_m: [0.0, 0.0, 1.0]     # paper: 1.0 m high
  fan_distance_m: 1.2                   # paper: fan 1.2 m upstream (-x_W), at the hover height
  gust_speed_m_s: 4.8                   # paper: jet centreline speed at the vehicle
  gust_on_s: 5.0                        # fan switched on
  rise_time_s: 0.5                      # assumed: fan spin-up (C^1 smoothstep)
  fan_diameter_m: 0.5                   # assumed: an industrial floor fan
  duration_s: 25.0                      # 5 s before the gust, 20 s of it
  recovery_threshold_m: 0.05            # recovered: deviation below this for the rest of the flight
  recovery_hold_s: 1.0                  # ... and for at least this long before the end
  sample_period_s: 0.01                 # CSV and metrics sampling
  start_s: 0.0                          # flight clock start
  integrator: rk4
  step_s: 0.001                         # fixed-step methods
  rtol: 1.0e-6                          # variable-step methods (also atol)
  turbulence:                           # Dryden on top of the jet (physics/wind_field.h), gusted flight only
    enabled: false
    sigma_m_s: [0.3, 0.3, 0.2]
    length_scale_m: [50.0, 25.0, 5.0]
    convection_speed_m_s: 4.8
  paper:
    max_deviation_m: 0.31
    mean_deviation_m: 0.12
    recovery_time_s: 12.0
)";

const study::StudySpec& Spec() {
  static const study::StudySpec spec{
      "gust",
      "Anti-disturbance (paper Sec. V): SPINNER hovers 1.0 m high, 1.2 m in front of a fan whose "
      "jet is 4.8 m/s at the vehicle; the fan switches on after 5 s. Flown by the flight stack "
      "(NMPC + INDI) on the simulated vehicle, with and without the fan; reports the maximum and "
      "mean deviation from the hover point and the recovery time.",
      std::string(physics::DefaultSpinnerYaml()) + kStudyYaml + std::string(examples::FlightConfigYaml())};
  return spec;
}

// --- Configuration -------------------------------------------------------------------

struct StudyConfig {
  Eigen::Vector3d hover = Eigen::Vector3d(0, 0, 1);
  double fan_distance_m = 1.2, gust_speed = 4.8, gust_on_s = 5, rise_s = 0.5, diameter_m = 0.5;
  double duration_s = 25, threshold_m = 0.05, hold_s = 1, sample_s = 0.01, start_s = 0.0;
  std::string integrator;
  double step_s = 1e-3, rtol = 1e-6;
  physics::DrydenParams dryden;
  double paper_max = 0.31, paper_mean = 0.12, paper_recovery = 12;
};

// "<Type>: [parameter ]<field> ..." from a block's parameter check -> ConfigError on
// prefix.<field> if that key exists; otherwise rethrows.
StudyConfig ReadStudy(const study::Config& c) {
  StudyConfig s;
  s.hover = study::Vector3(c, "study.hover_position_m");
  if (!(s.hover.z() > 0.3)) c.ThrowInvalid("study.hover_position_m", "the height must be above 0.3 m");
  s.fan_distance_m = study::Positive(c, "study.fan_distance_m");
  s.gust_speed = study::Positive(c, "study.gust_speed_m_s");
  s.gust_on_s = c.GetDouble("study.gust_on_s");
  s.duration_s = study::Positive(c, "study.duration_s");
  s.start_s = c.GetDouble("study.start_s");
  if (!(s.start_s >= 0.0) || !(s.start_s < s.duration_s / 10.0)) {
    c.ThrowInvalid("study.start_s", "must be >= 0 and below a tenth of study.duration_s");
  }
  if (!(s.gust_on_s > s.start_s) || !(s.gust_on_s < s.duration_s)) {
    c.ThrowInvalid("study.gust_on_s", "must lie inside the flight (start_s, duration_s)");
  }
  s.rise_s = c.GetDouble("study.rise_time_s");
  if (!(s.rise_s >= 0.0) || !(s.rise_s < s.duration_s - s.gust_on_s)) {
    c.ThrowInvalid("study.rise_time_s", "must be >= 0 and end before study.duration_s");
  }
  s.diameter_m = study::Positive(c, "study.fan_diameter_m");
  s.threshold_m = study::Positive(c, "study.recovery_threshold_m");
  s.hold_s = c.GetDouble("study.recovery_hold_s");
  if (!(s.hold_s >= 0.0) || !(s.hold_s < s.duration_s - s.gust_on_s)) {
    c.ThrowInvalid("study.recovery_hold_s", "must be >= 0 and shorter than the gust interval");
  }
  s.sample_s = study::Positive(c, "study.sample_period_s");
  if (!(s.sample_s <= (s.duration_s - s.gust_on_s) / 10.0)) {
    c.ThrowInvalid("study.sample_period_s", "must be at most a tenth of the gust interval");
  }
  s.integrator = c.GetString("study.integrator");
  const auto& names = systems::IntegratorNames();
  if (std::find(names.begin(), names.end(), s.integrator) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    c.ThrowInvalid("study.integrator", "unknown integrator (one of: " + list + ")");
  }
  s.step_s = study::Positive(c, "study.step_s");
  if (!(s.step_s <= s.sample_s)) c.ThrowInvalid("study.step_s", "must be at most study.sample_period_s");
  s.rtol = study::Positive(c, "study.rtol");
  s.dryden.enabled = c.GetBool("study.turbulence.enabled");
  s.dryden.sigma_m_s = study::Vector3(c, "study.turbulence.sigma_m_s");
  s.dryden.length_scale_m = study::Vector3(c, "study.turbulence.length_scale_m");
  s.dryden.convection_speed_m_s = c.GetDouble("study.turbulence.convection_speed_m_s");
  s.paper_max = study::Positive(c, "study.paper.max_deviation_m");
  s.paper_mean = study::Positive(c, "study.paper.mean_deviation_m");
  s.paper_recovery = study::Positive(c, "study.paper.recovery_time_s");
  return s;
}

physics::WindFieldParams GustWind(const study::Config& c, const StudyConfig& s) {
  physics::WindFieldParams w;
  w.jet.enabled = true;
  w.jet.position_m = s.hover - s.fan_distance_m * Eigen::Vector3d::UnitX();
  w.jet.direction = Eigen::Vector3d::UnitX();
  w.jet.diameter_m = s.diameter_m;
  w.jet.reference_distance_m = s.fan_distance_m;
  w.jet.reference_speed_m_s = s.gust_speed;
  w.jet.on_time_s = s.gust_on_s;
  w.jet.rise_time_s = s.rise_s;
  w.dryden = s.dryden;
  try {
    physics::ValidateWindFieldParams(w);
  } catch (const std::invalid_argument& e) {
    // "WindFieldParams: dryden.sigma_m_s must be ..." -> study.turbulence.*
    const std::string what = e.what();
    if (what.find("dryden.sigma") != std::string::npos) c.ThrowInvalid("study.turbulence.sigma_m_s", what);
    if (what.find("dryden.length") != std::string::npos) {
      c.ThrowInvalid("study.turbulence.length_scale_m", what);
    }
    if (what.find("dryden.convection") != std::string::npos) {
      c.ThrowInvalid("study.turbulence.convection_speed_m_s", what);
    }
    throw;
  }
  return w;
}

// --- One flight ---------------------------------------------------------------------------

struct Flight {
  std::vector<double> t, x, y, z, roll, pitch, tilt, yaw_rate, deviation, wind;
  std::vector<double> solve_ms;
  std::vector<std::array<double, 6>> solves_log;  // t, status, iterations, solve_ms, failures, cost
  double failures = 0, solves = 0, wall_s = 0, spin0 = 0;
  long long steps = 0;
};

Flight Fly(const SpinnerParams& vehicle, const physics::WindFieldParams& wind,
           const systems::StateSensorParams& sensor, const diagrams::FlightStackParams& stack_params,
           const StudyConfig& s, const physics::Scene* lio_scene, std::uint64_t seed, const std::string& label,
           bool progress) {
  systems::DiagramBuilder builder;
  diagrams::SimulatedVehicleParams vp;
  vp.vehicle = vehicle;
  vp.wind = wind;
  vp.state = sensor;
  vp.seed = seed;
  diagrams::FlightStackParams sp = stack_params;
  if (lio_scene != nullptr) {
    examples::PrepareLioFlight(*lio_scene, s.hover, SpinnerPlant(vehicle).CalcSteadyYawRate(), &vp, &sp);
  }
  const diagrams::SimulatedVehicle v = diagrams::AddSimulatedVehicle(&builder, vp);
  auto hover = std::make_shared<systems::planning::HoverTrajectory>(s.hover);
  const diagrams::FlightStack stack = diagrams::AddFlightStack(&builder, hover, sp);
  diagrams::ConnectFlightStack(&builder, v, stack);
  auto diagram = builder.Build();

  systems::Simulator sim(*diagram);
  systems::Context& root = sim.get_mutable_context();
  systems::Context* plant_context = &diagram->GetMutableSubsystemContext(*v.plant, &root);
  Flight f;
  f.spin0 = v.plant->CalcSteadyYawRate();
  physics::SpinnerState s0;
  s0.p_W = s.hover;
  s0.w_B = Eigen::Vector3d(0.0, 0.0, f.spin0);
  s0.rotor_rpm = v.plant->CalcHoverTrimRpm(f.spin0);
  v.plant->SetSpinnerState(plant_context, s0);
  root.SetTime(s.start_s);
  systems::IntegratorConfig config;
  config.step = s.step_s;
  config.variable.rtol = s.rtol;
  config.variable.atol = s.rtol;
  sim.set_integrator(systems::MakeIntegrator(s.integrator, config));

  const systems::Context& nmpc_context = diagram->GetSubsystemContext(*stack.nmpc, root);
  const systems::OutputPort& stats_port = stack.nmpc->get_stats_output_port();
  study::ProgressBar bar(label, s.duration_s, progress);
  double last_solves = 0;
  f.solve_ms.reserve(static_cast<size_t>(s.duration_s * stack_params.nmpc.rate_hz) + 8);
  sim.set_monitor([&](const systems::Context& c) {
    bar.Update(c.get_time());
    const Eigen::VectorXd& stats = stats_port.Eval(nmpc_context);
    if (stats[systems::NmpcStats::kSolves] != last_solves) {
      last_solves = stats[systems::NmpcStats::kSolves];
      f.solve_ms.push_back(stats[systems::NmpcStats::kSolveMs]);
      f.solves_log.push_back({c.get_time(), stats[systems::NmpcStats::kStatus],
                              stats[systems::NmpcStats::kIterations],
                              stats[systems::NmpcStats::kSolveMs],
                              stats[systems::NmpcStats::kFailures], stats[systems::NmpcStats::kCost]});
    }
  });
  sim.Initialize();

  auto record = [&](double t) {
    const physics::SpinnerState st = v.plant->GetSpinnerState(*plant_context);
    const Eigen::Matrix3d R = st.q_WB.normalized().toRotationMatrix();
    f.t.push_back(t);
    f.x.push_back(st.p_W.x());
    f.y.push_back(st.p_W.y());
    f.z.push_back(st.p_W.z());
    // ZYX Euler angles (roll, pitch of the spinning body) and the tilt of its thrust axis.
    f.roll.push_back(std::atan2(R(2, 1), R(2, 2)));
    f.pitch.push_back(std::asin(std::clamp(-R(2, 0), -1.0, 1.0)));
    f.tilt.push_back(std::acos(std::clamp(R(2, 2), -1.0, 1.0)));
    f.yaw_rate.push_back(st.w_B.z());
    f.deviation.push_back((st.p_W - s.hover).norm());
    f.wind.push_back(v.wind->CalcWind(t, st.p_W).norm());
  };
  const auto wall0 = std::chrono::steady_clock::now();
  record(s.start_s);
  // Samples at k sample_s (k >= 1) up to duration_s, which is always the last one.
  for (int k = 1;; ++k) {
    const double t = std::min(k * s.sample_s, s.duration_s);
    if (t > s.start_s) {
      sim.AdvanceTo(t);
      record(t);
    }
    if (t >= s.duration_s) break;
  }
  bar.Finish();
  f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const Eigen::VectorXd& stats = stats_port.Eval(nmpc_context);
  f.failures = stats[systems::NmpcStats::kFailures];
  f.solves = stats[systems::NmpcStats::kSolves];
  f.steps = sim.get_integrator().statistics().steps;
  return f;
}

struct Metrics {
  double rms_m = 0;  // over the same interval as the mean
  double max_m = 0, mean_m = 0, recovery_s = 0, mean_yaw_rate = 0, final_m = 0, peak_t = 0;
  double steady_m = 0;  // mean deviation over the last 5 s (or the last quarter of the gust)
  bool recovered = false;
};

Metrics Evaluate(const Flight& f, const StudyConfig& s) {
  Metrics m;
  double sum = 0, yaw = 0, steady = 0;
  int count = 0, steady_count = 0;
  const double window = std::min(5.0, 0.25 * (s.duration_s - s.gust_on_s));
  double last_above = -1.0;  // time of the last sample at or above the threshold
  for (size_t k = 0; k < f.t.size(); ++k) {
    if (f.t[k] < s.gust_on_s - 1e-9) continue;
    const double d = f.deviation[k];
    sum += d;
    m.rms_m += d * d;
    yaw += f.yaw_rate[k];
    ++count;
    if (d > m.max_m) {
      m.max_m = d;
      m.peak_t = f.t[k];
    }
    if (d >= s.threshold_m) last_above = f.t[k];
    if (f.t[k] >= s.duration_s - window - 1e-9) {
      steady += d;
      ++steady_count;
    }
  }
  m.mean_m = sum / std::max(count, 1);
  m.rms_m = std::sqrt(m.rms_m / std::max(count, 1));
  m.mean_yaw_rate = yaw / std::max(count, 1);
  m.steady_m = steady / std::max(steady_count, 1);
  m.final_m = f.deviation.back();
  const double end = f.t.back();
  if (last_above < 0.0) {
    m.recovered = true;  // never left the threshold band
    m.recovery_s = 0.0;
  } else if (end - last_above >= s.hold_s - 1e-9 && last_above < end) {
    m.recovered = true;
    m.recovery_s = last_above + s.sample_s - s.gust_on_s;  // the first sample below, for good
  } else {
    m.recovered = false;
    m.recovery_s = end - s.gust_on_s;
  }
  return m;
}

// --- The study ------------------------------------------------------------------------------

int Run(const study::StudyOptions& options) {
  const study::Config& config = options.config();
  const SpinnerParams vehicle = physics::LoadSpinnerParams(config.Sub("spinner"));
  const StudyConfig s = ReadStudy(config);
  const physics::WindFieldParams gust = GustWind(config, s);
  const diagrams::FlightStackParams stack = examples::LoadFlightStackParams(config, vehicle);
  const systems::StateSensorParams sensor = examples::LoadStateSensorParams(config);
  const bool progress = !options.quiet();
  const auto wall0 = std::chrono::steady_clock::now();

  // With estimator = lio the vehicle hovers in lio_scene (the garage's aisle by default).
  const bool lio = stack.estimator == diagrams::FlightStackParams::Estimator::kLio;
  physics::Scene lio_scene;
  if (lio) lio_scene = examples::LoadLioScene(config);
  const physics::Scene* scene = lio ? &lio_scene : nullptr;
  const Flight gusted = Fly(vehicle, gust, sensor, stack, s, scene, options.seed(), "gust", progress);
  const Flight still = Fly(vehicle, physics::WindFieldParams{}, sensor, stack, s, scene, options.seed(),
                           "still air", progress);
  const Metrics g = Evaluate(gusted, s);
  const Metrics c = Evaluate(still, s);
  std::vector<double> solve_ms = gusted.solve_ms;
  solve_ms.insert(solve_ms.end(), still.solve_ms.begin(), still.solve_ms.end());

  // --- results.json -------------------------------------------------------------------------
  study::Results results;
  results.Set("max_deviation_m", g.max_m);
  results.Set("estimator", lio ? "lio" : "state_sensor");
  results.Set("mean_deviation_m", g.mean_m);
  results.Set("recovery_time_s", g.recovery_s);
  results.Set("recovered", g.recovered);
  results.Set("paper_max_deviation_m", s.paper_max);
  results.Set("paper_mean_deviation_m", s.paper_mean);
  results.Set("paper_recovery_time_s", s.paper_recovery);
  results.Set("still_air.max_deviation_m", c.max_m);
  results.Set("still_air.mean_deviation_m", c.mean_m);
  results.Set("still_air.rms_deviation_m", c.rms_m);
  results.Set("still_air.mean_yaw_rate_rad_s", c.mean_yaw_rate);
  // The same recovery test on the still-air flight: the threshold against the noise floor.
  results.Set("still_air.recovered", c.recovered);
  results.Set("still_air.recovery_time_s", c.recovery_s);
  results.Set("still_air.nmpc_failures", static_cast<long long>(still.failures));
  results.Set("nmpc_failures", static_cast<long long>(gusted.failures + still.failures));
  study::SetSolveTimeStats(&results, "nmpc", solve_ms, 1e3 / stack.nmpc.rate_hz);
  results.Set("mean_yaw_rate_rad_s", g.mean_yaw_rate);
  results.Set("goals.max_deviation_below_paper", g.max_m < s.paper_max);
  results.Set("goals.mean_deviation_below_paper", g.mean_m < s.paper_mean);
  results.Set("goals.recovery_below_paper", g.recovered && g.recovery_s < s.paper_recovery);
  results.Set("gust.peak_time_s", g.peak_t);
  results.Set("gust.final_deviation_m", g.final_m);
  results.Set("gust.late_mean_deviation_m", g.steady_m);
  results.Set("gust.late_window_s", std::min(5.0, 0.25 * (s.duration_s - s.gust_on_s)));
  results.Set("gust.interval_s", std::vector<double>{s.gust_on_s, s.duration_s});
  results.Set("gust.nmpc_failures", static_cast<long long>(gusted.failures));
  results.Set("gust.trim_yaw_rate_rad_s", gusted.spin0);
  results.Set("setup.fan_position_m", std::vector<double>{gust.jet.position_m.x(),
                                                          gust.jet.position_m.y(),
                                                          gust.jet.position_m.z()});
  results.Set("setup.jet_speed_at_hover_m_s",
              physics::WindField(gust, options.seed()).CalcJet(s.duration_s, s.hover).norm());
  results.Set("setup.fan_diameter_m", s.diameter_m);
  results.Set("setup.rise_time_s", s.rise_s);
  results.Set("setup.turbulence", s.dryden.enabled);
  results.Set("setup.integrator", s.integrator);
  results.Set("setup.step_s", s.step_s);
  results.Set("setup.nmpc_rate_hz", stack.nmpc.rate_hz);
  results.Set("setup.indi", stack.use_indi);
  results.Set("flights.gust.wall_s", gusted.wall_s);
  results.Set("flights.gust.steps", gusted.steps);
  results.Set("flights.gust.nmpc_solves", static_cast<long long>(gusted.solves));
  results.Set("flights.still_air.wall_s", still.wall_s);
  results.Set("flights.still_air.steps", still.steps);
  results.Set("flights.still_air.nmpc_solves", static_cast<long long>(still.solves));
  results.Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());

  // --- CSV and figures --------------------------------------------------------------------------
  {
    study::CsvWriter csv(
        options.out_dir() / "gust.csv",
        {"t", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "tilt_rad", "yaw_rate_rad_s",
         "deviation_m", "wind_speed_m_s", "still_x_m", "still_y_m", "still_z_m", "still_roll_rad",
         "still_pitch_rad", "still_tilt_rad", "still_yaw_rate_rad_s", "still_deviation_m",
         "still_wind_speed_m_s", "threshold_m"});
    for (size_t k = 0; k < gusted.t.size(); ++k) {
      const bool ok = k < still.t.size();
      csv.AddRow({gusted.t[k], gusted.x[k], gusted.y[k], gusted.z[k], gusted.roll[k],
                  gusted.pitch[k], gusted.tilt[k], gusted.yaw_rate[k], gusted.deviation[k],
                  gusted.wind[k], ok ? still.x[k] : NAN, ok ? still.y[k] : NAN,
                  ok ? still.z[k] : NAN, ok ? still.roll[k] : NAN, ok ? still.pitch[k] : NAN,
                  ok ? still.tilt[k] : NAN, ok ? still.yaw_rate[k] : NAN,
                  ok ? still.deviation[k] : NAN, ok ? still.wind[k] : NAN, s.threshold_m});
    }
    csv.Close();
  }
  // Every NMPC update of each flight (the time is the first step after it).
  for (const auto& [flight, name] : {std::pair<const Flight*, const char*>{&gusted, "nmpc_gust.csv"},
                                     std::pair<const Flight*, const char*>{&still, "nmpc_still_air.csv"}}) {
    study::CsvWriter csv(options.out_dir() / name,
                            {"t", "status", "iterations", "solve_ms", "failures", "cost"});
    for (const auto& row : flight->solves_log) csv.AddRow(row.data(), row.size());
    csv.Close();
  }
  auto figure = [&](const std::string& file, std::vector<std::string> y, const std::string& title,
                    const std::string& ylabel) {
    study::FigureSpec fig;
    fig.file = file;
    fig.csv = "gust.csv";
    fig.y = std::move(y);
    fig.title = title;
    fig.xlabel = "t [s]";
    fig.ylabel = ylabel;
    results.AddFigure(fig);
  };
  figure("position.png", {"x_m", "y_m", "z_m", "still_x_m", "still_y_m", "still_z_m"},
         "Position with the fan (on at t = gust_on_s) and in still air", "position [m]");
  figure("attitude.png", {"roll_rad", "pitch_rad", "still_roll_rad", "still_pitch_rad"},
         "Roll and pitch (ZYX Euler) with the fan and in still air", "angle [rad]");
  figure("yaw_rate.png", {"yaw_rate_rad_s", "still_yaw_rate_rad_s"},
         "Yaw rate with the fan and in still air", "yaw rate [rad/s]");
  figure("deviation.png", {"deviation_m", "still_deviation_m", "threshold_m"},
         "Deviation from the hover point (threshold: recovered)", "|p - p_hover| [m]");
  figure("wind.png", {"wind_speed_m_s", "still_wind_speed_m_s"}, "Wind speed at the vehicle",
         "wind speed [m/s]");

  results.Write(options.out_dir(), options.name(), options.seed());
  if (!options.quiet()) {
    std::printf("gust: max %.3f m (paper %.2f), mean %.3f m (paper %.2f), recovery %.2f s%s "
                "(paper %.0f)\n",
                g.max_m, s.paper_max, g.mean_m, s.paper_mean, g.recovery_s,
                g.recovered ? "" : " (not recovered)", s.paper_recovery);
    std::printf("  still air: max %.3f m, mean %.3f m; NMPC failures %.0f; solve median %.2f ms, "
                "p99 %.2f ms; yaw rate %.2f rad/s\n",
                c.max_m, c.mean_m, gusted.failures + still.failures, study::Percentile(solve_ms, 0.5),
                study::Percentile(solve_ms, 0.99), g.mean_yaw_rate);
  }
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, spinner::Spec(), spinner::Run);
}
