// spinner-gust: the anti-disturbance study (paper Sec. V, "Anti-Disturbance Performance").
// SPINNER hovers 1.0 m high, 1.2 m in front of a fan whose jet is 4.8 m/s at the vehicle; the
// fan is switched on after 5 s. The paper measured a maximum deviation of about 0.31 m, a mean
// of 0.12 m, and a return to the hover point within 12 s.
//
//             +-> [WindField: fan jet (+ Dryden, off by default)] --wind--+
//             |                                                         v
//   rpm_cmd -> [SpinnerPlant] --> [Imu, RpmSensor, StateSensor] --> [FlightStack:
//      ^                                                              HoverTrajectory -> NMPC -> INDI]
//      +------------------------------------------------------------------+
//   (examples/support/simulated_flight.h: AddSimulatedVehicle + AddFlightStack + ConnectFlightStack)
//
// The fan sits at hover_position - fan_distance_m x_W, at the hover height, and blows along +x_W
// (physics/wind_field.h: a round turbulent jet whose centreline speed is gust_speed_m_s at the
// hover point); it is switched on at gust_on_s and is at full speed rise_time_s later (a C^1
// smoothstep). Assumed, not from the paper: its diameter (0.5 m, a floor fan) and rise time.
//
// Two flights with the same seed (same sensor noise), with the fan and in still air, each from
// a trimmed spinning hover at the hover point, flown by the flight stack on the StateSensor's
// output; RK4 at 1 ms by default; the NMPC's time limit is 0.5 s (in virtual time a slow solve
// delays nothing). Deviation d(t) = |p(t) - p_hover| (true position) over [gust_on_s,
// duration_s]: its maximum and mean, the recovery (examples/support/recovery.h), the same in
// still air, the NMPC's fallbacks (nmpc_failures) and solves over one period (nmpc_over_period).
// study.still_air: false skips the still-air flight (for sweeps, which only need the gusted
// one): results.json then has no still_air.* and no flights.still_air.*, nmpc_failures and
// nmpc_* are the gusted flight's, gust.csv and the figures have no still_* columns, and
// nmpc_still_air.csv is not written. setup.still_air records the choice.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "examples/support/flight_config.h"
#include "examples/support/recovery.h"
#include "examples/support/simulated_flight.h"
#include "examples/support/spinner_config.h"
#include "spinner/physics/wind_field.h"
#include "spinner/study/csv_table.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/planning/hover_trajectory.h"

namespace spinner {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;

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
  still_air: true                       # false: fly only with the fan (no still_air.* results)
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

const study::StudySpec kSpec{
    "gust",
    "Anti-disturbance (paper Sec. V): SPINNER hovers 1.0 m high, 1.2 m in front of a fan whose jet is 4.8 m/s at "
    "the vehicle; the fan switches on after 5 s. Flown by the flight stack (NMPC + INDI) on the simulated vehicle, "
    "with and without the fan; reports the maximum and mean deviation from the hover point and the recovery time.",
    std::string(physics::DefaultSpinnerYaml()) + kStudyYaml + std::string(examples::FlightConfigYaml())};

struct GustConfig {
  examples::FlightParams flight;
  Eigen::Vector3d hover = Eigen::Vector3d::Zero();
  double gust_on_s = 0, duration_s = 0, threshold_m = 0, hold_s = 0, sample_s = 0, start_s = 0;
  bool still_air = true;  // also fly in still air
  examples::IntegratorChoice integrator;
  physics::WindFieldParams wind;  // the fan (and turbulence)
  double paper_max = 0, paper_mean = 0, paper_recovery = 0;

  void Serialize(study::Archive* a) {
    flight.Serialize(a);
    physics::FanJetParams& fan = wind.jet;
    study::Archive s = a->Sub("study");
    s.Visit("hover_position_m", &hover, Between(-1e4, 1e4));
    s.Require("hover_position_m", hover.z() > 0.3, "the height must be above 0.3 m");
    s.Visit("fan_distance_m", &fan.reference_distance_m, Positive(100.0));
    s.Visit("gust_speed_m_s", &fan.reference_speed_m_s, Positive(50.0));
    s.Visit("gust_on_s", &gust_on_s, NonNegative(1e4));
    s.Visit("duration_s", &duration_s, Positive(1e4));
    s.Visit("start_s", &start_s, NonNegative(1e3));
    s.Require({"start_s", "duration_s"}, start_s < duration_s / 10, "start_s must be below a tenth of duration_s");
    const double gust_s = duration_s - gust_on_s;  // the gust interval
    s.Require({"gust_on_s", "duration_s", "start_s"}, gust_on_s > start_s && gust_s > 0,
              "gust_on_s must lie inside the flight (start_s, duration_s)");
    s.Visit("rise_time_s", &fan.rise_time_s, NonNegative(100.0));
    s.Require({"rise_time_s", "duration_s"}, fan.rise_time_s < gust_s, "the fan must be up before duration_s");
    s.Visit("fan_diameter_m", &fan.diameter_m, Positive(10.0));
    s.Visit("recovery_threshold_m", &threshold_m, Positive(10.0));
    s.Visit("recovery_hold_s", &hold_s, NonNegative(1e3));
    s.Require({"recovery_hold_s", "duration_s"}, hold_s < gust_s, "recovery_hold_s must be shorter than the gust");
    s.Visit("sample_period_s", &sample_s, Positive(1.0));
    s.Require({"sample_period_s", "duration_s"}, sample_s <= gust_s / 10, "the gust must last 10 samples at least");
    s.Visit("still_air", &still_air);
    integrator.Serialize(&s);  // integrator, step_s, rtol
    s.Require({"step_s", "sample_period_s"}, integrator.config.step <= sample_s, "step_s above sample_period_s");
    examples::VisitTurbulence(a, "study.turbulence", true, &wind.dryden);
    s.Visit("paper.max_deviation_m", &paper_max, Positive(10.0));
    s.Visit("paper.mean_deviation_m", &paper_mean, Positive(10.0));
    s.Visit("paper.recovery_time_s", &paper_recovery, Positive(1e3));
    fan.enabled = true;
    fan.position_m = hover - fan.reference_distance_m * Eigen::Vector3d::UnitX();
    fan.direction = Eigen::Vector3d::UnitX();
    fan.on_time_s = gust_on_s;
  }
};

std::unique_ptr<examples::SimulatedFlight> Fly(const GustConfig& c, const physics::WindFieldParams& wind,
                                               const physics::Scene* lio_scene, const study::StudyOptions& options,
                                               const std::string& label,
                                               const std::filesystem::path& replay_dir = {}) {
  examples::FlightSetup setup{c.flight, std::make_shared<systems::planning::HoverTrajectory>(c.hover), c.hover,
                              options.seed()};
  setup.wind = wind;
  setup.start_time_s = c.start_s;
  setup.scene = lio_scene;
  setup.integrator = c.integrator;
  setup.progress = {label, c.duration_s, !options.quiet()};
  setup.replay_dir = replay_dir;
  setup.replay_study = "gust";
  auto flight = std::make_unique<examples::SimulatedFlight>(setup);
  flight->FlySampled(c.duration_s, c.sample_s);
  flight->Finish();
  return flight;
}

// gust.csv's columns for each flight: {its name, the trace's column}.
constexpr std::pair<const char*, const char*> kGustColumns[] = {
    {"x_m", "true_x_m"}, {"y_m", "true_y_m"}, {"z_m", "true_z_m"}, {"roll_rad", "roll_rad"}, {"pitch_rad", "pitch_rad"},
    {"tilt_rad", "tilt_rad"}, {"yaw_rate_rad_s", "yaw_rate_rad_s"}, {"deviation_m", "tracking_error_m"},
    {"wind_speed_m_s", "wind_speed_m_s"}};

void Run(const study::StudyOptions& options, const GustConfig& c, study::Results* results) {
  const auto wall0 = std::chrono::steady_clock::now();
  // With estimator = lio the vehicle hovers in lio_scene (the garage's aisle by default).
  const std::unique_ptr<physics::Scene> lio_scene = examples::LoadLioSceneIfNeeded(c.flight, options.config());
  const auto gusted = Fly(c, c.wind, lio_scene.get(), options, "gust", options.out_dir() / "replay");
  const std::unique_ptr<examples::SimulatedFlight> still =
      c.still_air ? Fly(c, physics::WindFieldParams{}, lio_scene.get(), options, "still air") : nullptr;
  const double late_window_s = std::min(5.0, 0.25 * (c.duration_s - c.gust_on_s));
  const auto recovery = [&](const examples::SimulatedFlight& f) {
    return examples::CalcRecovery(f.trace().t, f.trace().tracking_error, c.gust_on_s, c.threshold_m, c.hold_s,
                                  c.sample_s, c.duration_s, late_window_s);
  };
  const examples::WindowStats g = examples::CalcWindowStats(gusted->trace(), c.gust_on_s - 1e-9);
  const examples::Recovery gr = recovery(*gusted);
  const double failures = gusted->nmpc_failures() + (still ? still->nmpc_failures() : 0);
  examples::NmpcLog nmpc = gusted->nmpc();
  if (still) nmpc.Append(still->nmpc());

  // --- results.json -------------------------------------------------------------------------
  results->Set("max_deviation_m", g.max);
  results->Set("estimator", c.flight.estimator_name());
  results->Set("mean_deviation_m", g.mean);
  results->Set("recovery_time_s", gr.recovery_s);
  results->Set("recovered", gr.recovered);
  results->Set("paper_max_deviation_m", c.paper_max);
  results->Set("paper_mean_deviation_m", c.paper_mean);
  results->Set("paper_recovery_time_s", c.paper_recovery);
  examples::WindowStats s;
  if (still) {
    s = examples::CalcWindowStats(still->trace(), c.gust_on_s - 1e-9);
    const examples::Recovery sr = recovery(*still);
    results->Set("still_air.max_deviation_m", s.max);
    results->Set("still_air.mean_deviation_m", s.mean);
    results->Set("still_air.rms_deviation_m", s.rms);
    results->Set("still_air.mean_yaw_rate_rad_s", s.mean_yaw_rate);
    // The same recovery test on the still-air flight: the threshold against the noise floor.
    results->Set("still_air.recovered", sr.recovered);
    results->Set("still_air.recovery_time_s", sr.recovery_s);
    results->Set("still_air.nmpc_failures", static_cast<long long>(still->nmpc_failures()));
  }
  results->Set("nmpc_failures", static_cast<long long>(failures));
  study::SetSolveTimeStats(results, "nmpc", nmpc.solve_ms, 1e3 / c.flight.stack.nmpc.rate_hz);
  results->Set("mean_yaw_rate_rad_s", g.mean_yaw_rate);
  results->Set("goals.max_deviation_below_paper", g.max < c.paper_max);
  results->Set("goals.mean_deviation_below_paper", g.mean < c.paper_mean);
  results->Set("goals.recovery_below_paper", gr.recovered && gr.recovery_s < c.paper_recovery);
  results->Set("gust.peak_time_s", g.peak_time_s);
  results->Set("gust.final_deviation_m", gusted->trace().tracking_error.back());
  results->Set("gust.late_mean_deviation_m", gr.late_mean);
  results->Set("gust.late_window_s", late_window_s);
  results->Set("gust.interval_s", std::vector<double>{c.gust_on_s, c.duration_s});
  results->Set("gust.nmpc_failures", static_cast<long long>(gusted->nmpc_failures()));
  results->Set("gust.trim_yaw_rate_rad_s", gusted->trim_yaw_rate_rad_s());
  const Eigen::Vector3d& fan = c.wind.jet.position_m;
  results->Set("setup.fan_position_m", std::vector<double>(fan.data(), fan.data() + 3));
  results->Set("setup.jet_speed_at_hover_m_s",
               physics::WindField(c.wind, options.seed()).CalcJet(c.duration_s, c.hover).norm());
  results->Set("setup.fan_diameter_m", c.wind.jet.diameter_m);
  results->Set("setup.rise_time_s", c.wind.jet.rise_time_s);
  results->Set("setup.turbulence", c.wind.dryden.enabled);
  results->Set("setup.integrator", c.integrator.name);
  results->Set("setup.step_s", c.integrator.config.step);
  results->Set("setup.nmpc_rate_hz", c.flight.stack.nmpc.rate_hz);
  results->Set("setup.indi", c.flight.stack.use_indi);
  results->Set("setup.still_air", c.still_air);
  for (const auto& [flight, name] : {std::pair{gusted.get(), "gust"}, std::pair{still.get(), "still_air"}}) {
    if (flight == nullptr) continue;
    results->Set("flights." + std::string(name) + ".wall_s", flight->wall_s());
    results->Set("flights." + std::string(name) + ".steps", flight->integrator_steps());
    results->Set("flights." + std::string(name) + ".nmpc_solves", static_cast<long long>(flight->nmpc_solves()));
  }
  results->Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());

  // --- CSV and figures --------------------------------------------------------------------------
  study::CsvTable table;
  table.Add("t", gusted->trace().t);
  for (const auto& [flight, tag] : {std::pair{gusted.get(), ""}, std::pair{still.get(), "still_"}}) {
    if (flight == nullptr) continue;
    for (const auto& [name, column] : kGustColumns) table.Add(tag + std::string(name), flight->trace().Column(column));
  }
  table.AddConstant("threshold_m", c.threshold_m);
  table.Write(options.out_dir() / "gust.csv");
  // Every NMPC update of each flight (the time is the first step after it).
  gusted->nmpc().Write(options.out_dir() / "nmpc_gust.csv");
  if (still) still->nmpc().Write(options.out_dir() / "nmpc_still_air.csv");
  // Each figure's columns: the gusted flight's, the still-air flight's (if flown), the rest.
  const auto figure = [&](const char* file, std::vector<std::string> y, std::vector<std::string> still_y,
                          std::vector<std::string> other_y, const std::string& title, const char* ylabel) {
    if (still) y.insert(y.end(), still_y.begin(), still_y.end());
    y.insert(y.end(), other_y.begin(), other_y.end());
    results->AddFigure({file, "gust.csv", "t", std::move(y), title, "t [s]", ylabel});
  };
  const std::string and_still = still ? " and in still air" : "";
  figure("position.png", {"x_m", "y_m", "z_m"}, {"still_x_m", "still_y_m", "still_z_m"}, {},
         "Position with the fan (on at t = gust_on_s)" + and_still, "position [m]");
  figure("attitude.png", {"roll_rad", "pitch_rad"}, {"still_roll_rad", "still_pitch_rad"}, {},
         "Roll and pitch (ZYX Euler) with the fan" + and_still, "angle [rad]");
  figure("yaw_rate.png", {"yaw_rate_rad_s"}, {"still_yaw_rate_rad_s"}, {}, "Yaw rate with the fan" + and_still,
         "yaw rate [rad/s]");
  figure("deviation.png", {"deviation_m"}, {"still_deviation_m"}, {"threshold_m"},
         "Deviation from the hover point (threshold: recovered)", "|p - p_hover| [m]");
  figure("wind.png", {"wind_speed_m_s"}, {"still_wind_speed_m_s"}, {}, "Wind speed at the vehicle",
         "wind speed [m/s]");

  if (options.quiet()) return;
  std::printf("gust: max %.3f m (paper %.2f), mean %.3f m (paper %.2f), recovery %.2f s%s (paper %.0f)\n", g.max,
              c.paper_max, g.mean, c.paper_mean, gr.recovery_s, gr.recovered ? "" : " (not recovered)",
              c.paper_recovery);
  if (still) std::printf("  still air: max %.3f m, mean %.3f m;", s.max, s.mean);
  std::printf("%s NMPC failures %.0f; solve median %.2f ms, p99 %.2f ms; yaw rate %.2f rad/s\n", still ? "" : " ",
              failures, study::Percentile(nmpc.solve_ms, 0.5), study::Percentile(nmpc.solve_ms, 0.99),
              g.mean_yaw_rate);
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
