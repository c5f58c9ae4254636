// spinner-plates: the anti-torque plate study (paper Sec. IV-A and its plate
// figure). SPINNER takes off from the ground, hovers at 1 m under the hover
// controller, and spins up until the plates' aerodynamic yaw damping balances
// the rotors' net drag torque; with plates of 20, 30 and 40 mm the paper
// measured 15.2, 9.3 and 5.4 rad/s.
//
//   [Constant p_ref] --> [HoverController] --rpm_cmd--> [SpinnerPlant] --state--+--> [VectorLog]
//                               ^                          ^ wind               |
//                               +------------ state -------|--------------------+
//                                          [Constant 0] ---+
//
// 1. Fit the plate model's two coefficients (physics/anti_torque_plate.h: the
//    crossflow drag coefficient C_D and the swirl ratio k_s) so that the
//    plant's quasi-static steady yaw rate (SpinnerPlant::CalcSteadyYawRate)
//    matches the paper at 20, 30 and 40 mm: Levenberg-Marquardt on the log
//    ratios. And again on 20 and 40 mm only (leave one out).
// 2. Fly each width from the ground with the fitted coefficients; the steady
//    yaw rate is the mean over the last steady_window_s, the spin-up time runs
//    from lift-off to the first time the yaw rate reaches spin_up_fraction of it.
//    Fly 30 mm with the leave-one-out coefficients, and 25 mm with the full fit.
//
// results.json: yaw_rate_rad_s {"20", "30", "40"} (flown, steady mean),
// paper_yaw_rate_rad_s, fit (coefficients and their meaning), leave_one_out_pct
// (|error| of the 30 mm rate flown with the 20/40 mm fit), spin_up_time_s, check_25mm.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/LU>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/study/config_values.h"
#include "spinner/study/csv_writer.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/results.h"
#include "examples/support/spinner_hover.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/controllers/hover_controller.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using study::Config;
using study::Positive;
using physics::SpinnerParams;
using physics::SpinnerPlant;

constexpr const char* kStudyYaml = R"(study:
  widths_mm: [20.0, 30.0, 40.0]          # the paper's plates (77 mm long)
  paper_yaw_rate_rad_s: [15.2, 9.3, 5.4] # the paper's averages, one per width
  check_width_mm: 25.0                   # must land between the 20 and 30 mm rates
  fit: true                              # false: fly the coefficients of spinner.plates
  hover_altitude_m: 1.0
  duration_s: 25.0
  steady_window_s: 5.0                   # steady yaw rate = mean over the last ... s
  spin_up_fraction: 0.9
  sample_period_s: 0.01
  integrator: arkode-dp
  rtol: 1.0e-6
  sweep_widths_mm: [10.0, 50.0]          # quasi-static yaw rate against width, this range
controller:                              # systems/controllers/hover_controller.h
  position_gain_1_s: 1.0
  velocity_gain_1_s: 2.5
  max_speed_m_s: 1.0
  altitude_gain_1_s: 1.5
  climb_rate_gain_1_s: 5.0
  altitude_integral_gain: 1.0
  max_climb_rate_m_s: 0.8
  max_integral_accel_m_s2: 2.0
  integral_band_m: 0.2
  max_tilt_rad: 0.35
  attitude_frequency_rad_s: 14.0
  attitude_damping: 0.8
)";

const study::StudySpec& Spec() {
  static const study::StudySpec spec{
      "plates",
      "Anti-torque plates of 20, 30 and 40 mm (paper Sec. IV-A): fit the plate model's two "
      "coefficients to the paper's hover yaw rates, fly each width from take-off to a steady "
      "spin, check a leave-one-out prediction and a 25 mm plate.",
      std::string(physics::DefaultSpinnerYaml()) + kStudyYaml};
  return spec;
}

// --- Configuration -------------------------------------------------------------------

struct StudyConfig {
  std::vector<double> widths_mm, paper_rad_s;
  double check_width_mm = 25, altitude_m = 1, duration_s = 25, window_s = 5, fraction = 0.9;
  double sample_s = 0.01, rtol = 1e-6;
  bool fit = true;
  std::string integrator;
  double sweep_lo_mm = 10, sweep_hi_mm = 50;
};

StudyConfig ReadStudy(const study::Config& c, const SpinnerParams& vehicle) {
  StudyConfig s;
  s.widths_mm = c.GetDoubles("study.widths_mm");
  s.paper_rad_s = c.GetDoubles("study.paper_yaw_rate_rad_s");
  if (s.widths_mm.size() != 3) c.ThrowInvalid("study.widths_mm", "needs three widths");
  if (s.paper_rad_s.size() != s.widths_mm.size()) {
    c.ThrowInvalid("study.paper_yaw_rate_rad_s", "needs one rate per width");
  }
  for (size_t i = 0; i < 3; ++i) {
    if (!(s.widths_mm[i] > 0.0) || (i > 0 && !(s.widths_mm[i] > s.widths_mm[i - 1]))) {
      c.ThrowInvalid("study.widths_mm", "must be positive and increasing");
    }
    if (!(s.paper_rad_s[i] > 0.0)) c.ThrowInvalid("study.paper_yaw_rate_rad_s", "must be positive");
    if (!(s.widths_mm[i] * 1e-3 < 2.0 * vehicle.rotor_xy_m[0].norm())) {
      c.ThrowInvalid("study.widths_mm", "a plate must be narrower than twice the hub radius");
    }
  }
  s.check_width_mm = study::Positive(c, "study.check_width_mm");
  s.fit = c.GetBool("study.fit");
  s.altitude_m = study::Positive(c, "study.hover_altitude_m");
  s.duration_s = study::Positive(c, "study.duration_s");
  s.window_s = study::Positive(c, "study.steady_window_s");
  if (!(s.window_s < s.duration_s)) c.ThrowInvalid("study.steady_window_s", "must be below study.duration_s");
  s.fraction = study::Positive(c, "study.spin_up_fraction");
  if (!(s.fraction < 1.0)) c.ThrowInvalid("study.spin_up_fraction", "must be below 1");
  s.sample_s = study::Positive(c, "study.sample_period_s");
  if (!(s.sample_s <= s.window_s / 10.0)) {
    c.ThrowInvalid("study.sample_period_s", "must be at most a tenth of study.steady_window_s");
  }
  s.integrator = c.GetString("study.integrator");
  const auto& names = systems::IntegratorNames();
  if (std::find(names.begin(), names.end(), s.integrator) == names.end()) {
    std::string list;
    for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
    c.ThrowInvalid("study.integrator", "unknown integrator (one of: " + list + ")");
  }
  s.rtol = study::Positive(c, "study.rtol");
  const auto sweep = c.GetDoubles("study.sweep_widths_mm");
  if (sweep.size() != 2 || !(sweep[0] > 0.0) || !(sweep[1] > sweep[0])) {
    c.ThrowInvalid("study.sweep_widths_mm", "needs [lo, hi] with 0 < lo < hi");
  }
  s.sweep_lo_mm = sweep[0];
  s.sweep_hi_mm = sweep[1];
  return s;
}

systems::HoverControllerParams ReadController(const study::Config& c) {
  systems::HoverControllerParams p;
  p.position_gain_1_s = c.GetDouble("controller.position_gain_1_s");
  p.velocity_gain_1_s = c.GetDouble("controller.velocity_gain_1_s");
  p.max_speed_m_s = c.GetDouble("controller.max_speed_m_s");
  p.altitude_gain_1_s = c.GetDouble("controller.altitude_gain_1_s");
  p.climb_rate_gain_1_s = c.GetDouble("controller.climb_rate_gain_1_s");
  p.altitude_integral_gain = c.GetDouble("controller.altitude_integral_gain");
  p.max_climb_rate_m_s = c.GetDouble("controller.max_climb_rate_m_s");
  p.max_integral_accel_m_s2 = c.GetDouble("controller.max_integral_accel_m_s2");
  p.integral_band_m = c.GetDouble("controller.integral_band_m");
  p.max_tilt_rad = c.GetDouble("controller.max_tilt_rad");
  p.attitude_frequency_rad_s = c.GetDouble("controller.attitude_frequency_rad_s");
  p.attitude_damping = c.GetDouble("controller.attitude_damping");
  try {
    systems::ValidateHoverControllerParams(p);
  } catch (const std::invalid_argument& e) {
    // "HoverControllerParams: <field> must be ..." -> the key of that field.
    const std::string what = e.what();
    const auto start = what.find(": ") + 2;
    const std::string field = what.substr(start, what.find(' ', start) - start);
    if (c.Has("controller." + field)) c.ThrowInvalid("controller." + field, what.substr(start));
    throw;
  }
  return p;
}

std::string Key(double width_mm) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", width_mm);
  return buffer;
}

// --- The fit ---------------------------------------------------------------------------

SpinnerParams WithPlate(SpinnerParams p, double width_mm, double drag, double swirl) {
  p.plates_enabled = true;
  p.plate.width_m = 1e-3 * width_mm;
  p.plate.crossflow_drag_coeff = drag;
  p.plate.swirl_ratio = swirl;
  return p;
}

double QuasiStaticRate(const SpinnerParams& vehicle, double width_mm, double drag, double swirl) {
  return SpinnerPlant(WithPlate(vehicle, width_mm, drag, swirl)).CalcSteadyYawRate();
}

struct FitResult {
  double drag = 0, swirl = 0;
  int iterations = 0;
  std::vector<double> model_rad_s;  // quasi-static, at the fitted widths
};

// Levenberg-Marquardt on x = (ln C_D, ln k_s), residuals ln(r_model / r_paper).
FitResult FitPlates(const SpinnerParams& vehicle, const std::vector<double>& widths,
                    const std::vector<double>& targets, double drag0, double swirl0) {
  const int n = static_cast<int>(widths.size());
  auto residuals = [&](const Eigen::Vector2d& x) {
    Eigen::VectorXd r(n);
    for (int i = 0; i < n; ++i) {
      double rate = -1.0;
      try {
        rate = QuasiStaticRate(vehicle, widths[static_cast<size_t>(i)], std::exp(x[0]),
                               std::exp(x[1]));
      } catch (const std::runtime_error&) {
      }
      r[i] = rate > 0.0 ? std::log(rate / targets[static_cast<size_t>(i)]) : 10.0;
    }
    return r;
  };
  Eigen::Vector2d x(std::log(drag0), std::log(swirl0));
  Eigen::VectorXd r = residuals(x);
  double lambda = 1e-3;
  FitResult fit;
  for (fit.iterations = 0; fit.iterations < 60 && r.squaredNorm() > 1e-20; ++fit.iterations) {
    Eigen::MatrixXd J(n, 2);
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d xj = x;
      xj[j] += 1e-6;
      J.col(j) = (residuals(xj) - r) / 1e-6;
    }
    const Eigen::Matrix2d A = J.transpose() * J;
    const Eigen::Vector2d g = J.transpose() * r;
    bool improved = false;
    for (int tries = 0; tries < 20 && !improved; ++tries) {
      Eigen::Matrix2d damped = A;
      damped.diagonal() *= 1.0 + lambda;
      const Eigen::Vector2d step = -damped.lu().solve(g);
      const Eigen::VectorXd r_new = residuals(x + step);
      if (r_new.squaredNorm() < r.squaredNorm()) {
        x += step;
        r = r_new;
        lambda = std::max(lambda / 3.0, 1e-9);
        improved = true;
        if (step.norm() < 1e-10) fit.iterations = 1000;  // converged
      } else {
        lambda *= 4.0;
      }
    }
    if (!improved) break;
  }
  fit.drag = std::exp(x[0]);
  fit.swirl = std::exp(x[1]);
  if (!std::isfinite(fit.drag) || !std::isfinite(fit.swirl) || !(r.norm() < 1.0)) {
    throw std::runtime_error("the plate fit did not converge (C_D " + std::to_string(fit.drag) +
                             ", k_s " + std::to_string(fit.swirl) + ", |ln error| " +
                             std::to_string(r.norm()) + ")");
  }
  for (int i = 0; i < n; ++i) fit.model_rad_s.push_back(targets[static_cast<size_t>(i)] * std::exp(r[i]));
  return fit;
}

// --- One flight ---------------------------------------------------------------------------

struct Flight {
  std::vector<double> t, yaw_rate, altitude;
  double steady_rad_s = 0, steady_std = 0, takeoff_s = 0, spin_up_s = 0, final_altitude_m = 0;
  double wall_s = 0, quasi_static_rad_s = 0;
  long long steps = 0, rhs_evals = 0;
};

Flight Fly(const SpinnerParams& vehicle, const systems::HoverControllerParams& control,
           const StudyConfig& s, const std::string& label, bool progress) {
  systems::DiagramBuilder builder;
  auto* plant = builder.AddNamedSystem<SpinnerPlant>("plant", vehicle);
  auto* controller = builder.AddNamedSystem<systems::HoverController>(
      "controller", physics::MakeVehicleModel(vehicle), control);
  auto* ref = builder.AddNamedSystem<systems::Constant>("position_ref",
                                                       Eigen::Vector3d(0.0, 0.0, s.altitude_m));
  auto* still = builder.AddNamedSystem<systems::Constant>("still_air", Eigen::Vector3d::Zero());
  systems::VectorLogOptions log_options;
  log_options.period = s.sample_s;
  log_options.reserve = static_cast<int>(s.duration_s / s.sample_s) + 2;
  auto* log = builder.AddNamedSystem<systems::VectorLog>("log", vehicle::BodyState::kSize, log_options);
  builder.Connect(plant->get_state_output_port(), controller->get_state_input_port());
  builder.Connect(ref->get_output_port(0), controller->get_position_ref_input_port());
  builder.Connect(controller->get_rpm_cmd_output_port(), plant->get_rpm_cmd_input_port());
  builder.Connect(still->get_output_port(0), plant->get_wind_input_port());
  builder.Connect(plant->get_state_output_port(), log->get_input_port(0));
  auto diagram = builder.Build();

  systems::Simulator sim(*diagram);
  plant->SetRestingOnGround(&diagram->GetMutableSubsystemContext(*plant, &sim.get_mutable_context()),
                            0.0, 0.0, 0.0);
  systems::IntegratorConfig config;
  config.variable.rtol = s.rtol;
  config.variable.atol = s.rtol;
  sim.set_integrator(systems::MakeIntegrator(s.integrator, config));
  study::ProgressBar bar(label, s.duration_s, progress);
  sim.set_monitor([&](const systems::Context& c) { bar.Update(c.get_time()); });
  const auto wall0 = std::chrono::steady_clock::now();
  sim.AdvanceTo(s.duration_s + 0.5 * s.sample_s);  // the sample at duration_s included
  bar.Finish();

  Flight f;
  f.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  f.steps = sim.get_integrator().statistics().steps;
  f.rhs_evals = sim.get_integrator().statistics().rhs_evals;
  const auto& record = log->GetLog(diagram->GetSubsystemContext(*log, sim.get_context()));
  for (int k = 0; k < record.num_samples(); ++k) {
    f.t.push_back(record.time(k));
    f.yaw_rate.push_back(vehicle::BodyState::AngularVelocity(record.value(k)).z());
    f.altitude.push_back(vehicle::BodyState::Position(record.value(k)).z());
  }
  // Steady: the mean (and spread) over the last window.
  double sum = 0, sum2 = 0;
  int count = 0;
  for (size_t k = 0; k < f.t.size(); ++k) {
    if (f.t[k] >= s.duration_s - s.window_s - 1e-9) {
      sum += f.yaw_rate[k];
      sum2 += f.yaw_rate[k] * f.yaw_rate[k];
      ++count;
    }
  }
  f.steady_rad_s = sum / count;
  f.steady_std = std::sqrt(std::max(0.0, sum2 / count - f.steady_rad_s * f.steady_rad_s));
  f.final_altitude_m = f.altitude.back();
  // Lift-off: the feet 5 mm clear of the ground; spin-up from there.
  const double clear = vehicle.gear_height_m + 0.005;
  f.takeoff_s = std::numeric_limits<double>::quiet_NaN();
  f.spin_up_s = std::numeric_limits<double>::quiet_NaN();
  for (size_t k = 0; k < f.t.size(); ++k) {
    if (std::isnan(f.takeoff_s) && f.altitude[k] > clear) f.takeoff_s = f.t[k];
    if (!std::isnan(f.takeoff_s) && f.yaw_rate[k] >= s.fraction * f.steady_rad_s) {
      f.spin_up_s = f.t[k] - f.takeoff_s;
      break;
    }
  }
  return f;
}

double Pct(double value, double reference) { return 100.0 * (value - reference) / reference; }

// --- The study ------------------------------------------------------------------------------

int Run(const study::StudyOptions& options) {
  const study::Config& config = options.config();
  const SpinnerParams vehicle = physics::LoadSpinnerParams(config.Sub("spinner"));
  const StudyConfig s = ReadStudy(config, vehicle);
  const systems::HoverControllerParams control = ReadController(config);
  const bool progress = !options.quiet();
  study::Results results;
  const auto wall0 = std::chrono::steady_clock::now();

  // 1. The fit (quasi-static balance of the plant), on all three widths and leaving 30 out.
  FitResult fit, loo;
  if (s.fit) {
    fit = FitPlates(vehicle, s.widths_mm, s.paper_rad_s, vehicle.plate.crossflow_drag_coeff,
                    vehicle.plate.swirl_ratio);
    loo = FitPlates(vehicle, {s.widths_mm[0], s.widths_mm[2]}, {s.paper_rad_s[0], s.paper_rad_s[2]},
                    fit.drag, fit.swirl);
  } else {
    fit.drag = loo.drag = vehicle.plate.crossflow_drag_coeff;
    fit.swirl = loo.swirl = vehicle.plate.swirl_ratio;
    for (double w : s.widths_mm) fit.model_rad_s.push_back(QuasiStaticRate(vehicle, w, fit.drag, fit.swirl));
  }

  // 2. Fly.
  std::vector<Flight> flights;
  for (size_t i = 0; i < 3; ++i) {
    const double w = s.widths_mm[i];
    flights.push_back(Fly(WithPlate(vehicle, w, fit.drag, fit.swirl), control, s,
                          "plates " + Key(w) + " mm", progress));
    flights.back().quasi_static_rad_s = fit.model_rad_s[i];
  }
  const Flight loo_flight = Fly(WithPlate(vehicle, s.widths_mm[1], loo.drag, loo.swirl), control, s,
                                "leave-one-out " + Key(s.widths_mm[1]) + " mm", progress);
  const Flight check = Fly(WithPlate(vehicle, s.check_width_mm, fit.drag, fit.swirl), control, s,
                           "plates " + Key(s.check_width_mm) + " mm", progress);

  // --- results.json -------------------------------------------------------------------------
  study::Results rates, paper, spin_up, errors, quasi, takeoff;
  for (size_t i = 0; i < 3; ++i) {
    const std::string k = Key(s.widths_mm[i]);
    rates.Set(k, flights[i].steady_rad_s);
    paper.Set(k, s.paper_rad_s[i]);
    spin_up.Set(k, flights[i].spin_up_s);
    errors.Set(k, Pct(flights[i].steady_rad_s, s.paper_rad_s[i]));
    quasi.Set(k, flights[i].quasi_static_rad_s);
    takeoff.Set(k, flights[i].takeoff_s);
  }
  results.Set("yaw_rate_rad_s", rates);
  results.Set("paper_yaw_rate_rad_s", paper);
  results.Set("error_pct", errors);

  // The hover induced velocity, for the coefficients' physical reading.
  const SpinnerPlant reference(WithPlate(vehicle, s.widths_mm[1], fit.drag, fit.swirl));
  const double thrust = vehicle.mass_kg * vehicle.gravity_m_s2 / 3.0;
  const double v_i = reference.rotor_aero().CalcInducedVelocity(thrust);
  const double momentum_swirl = vehicle.torque_coeff_m * thrust /
                                (vehicle.air_density_kg_m3 * reference.rotor_aero().disk_area_m2() *
                                 v_i * 0.6 * vehicle.rotor_radius_m);
  study::Results f;
  f.Set("crossflow_drag_coeff", fit.drag);
  f.Set("swirl_ratio", fit.swirl);
  study::Results meaning;
  meaning.Set("crossflow_drag_coeff",
              "C_D: normal-force coefficient of each plate half, N = 1/2 rho C_D (S/2) |c| c for "
              "crossflow c (a flat plate broadside has 1.2-2)");
  meaning.Set("swirl_ratio",
              "k_s: the rotor wake's swirl speed at the plate over the rotor's induced velocity, "
              "v_t = k_s v_i; damping ~ C_D k_s w, recovered torque ~ C_D k_s^2 w^2");
  f.Set("meaning", meaning);
  f.Set("method", s.fit ? "Levenberg-Marquardt on ln(rate / paper) of the plant's quasi-static "
                          "steady yaw rate at the three widths"
                        : "not fitted: spinner.plates coefficients");
  f.Set("swirl_speed_m_s", fit.swirl * v_i);
  f.Set("momentum_theory_swirl_speed_m_s", momentum_swirl);
  f.Set("induced_velocity_m_s", v_i);
  f.Set("quasi_static_yaw_rate_rad_s", quasi);
  f.Set("iterations", fit.iterations);
  study::Results loo_fit;
  loo_fit.Set("crossflow_drag_coeff", loo.drag);
  loo_fit.Set("swirl_ratio", loo.swirl);
  f.Set("leave_one_out", loo_fit);
  results.Set("fit", f);

  const double loo_pct = Pct(loo_flight.steady_rad_s, s.paper_rad_s[1]);
  results.Set("leave_one_out_pct", std::abs(loo_pct));
  results.Set("leave_one_out.width_mm", s.widths_mm[1]);
  results.Set("leave_one_out.yaw_rate_rad_s", loo_flight.steady_rad_s);
  results.Set("leave_one_out.signed_pct", loo_pct);
  results.Set("spin_up_time_s", spin_up);
  results.Set("takeoff_time_s", takeoff);
  results.Set("check_25mm.width_mm", s.check_width_mm);
  results.Set("check_25mm.yaw_rate_rad_s", check.steady_rad_s);
  const double lo = std::min(flights[0].steady_rad_s, flights[1].steady_rad_s);
  const double hi = std::max(flights[0].steady_rad_s, flights[1].steady_rad_s);
  results.Set("check_25mm.between_20_and_30", check.steady_rad_s > lo && check.steady_rad_s < hi);
  for (size_t i = 0; i < 3; ++i) {
    const std::string k = "flights." + Key(s.widths_mm[i]);
    results.Set(k + ".steady_std_rad_s", flights[i].steady_std);
    results.Set(k + ".final_altitude_m", flights[i].final_altitude_m);
    results.Set(k + ".steps", flights[i].steps);
    results.Set(k + ".rhs_evals", flights[i].rhs_evals);
    results.Set(k + ".wall_s", flights[i].wall_s);
  }
  results.Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());

  // --- CSV and figures --------------------------------------------------------------------------
  {
    std::vector<std::string> columns{"t"};
    for (double w : s.widths_mm) columns.push_back("yaw_rate_" + Key(w) + "mm_rad_s");
    for (double w : s.widths_mm) columns.push_back("paper_" + Key(w) + "mm_rad_s");
    for (double w : s.widths_mm) columns.push_back("altitude_" + Key(w) + "mm_m");
    study::CsvWriter csv(options.out_dir() / "yaw_rate.csv", columns);
    for (size_t k = 0; k < flights[0].t.size(); ++k) {
      std::vector<double> row{flights[0].t[k]};
      for (const Flight& fl : flights) row.push_back(k < fl.yaw_rate.size() ? fl.yaw_rate[k] : NAN);
      for (double p : s.paper_rad_s) row.push_back(p);
      for (const Flight& fl : flights) row.push_back(k < fl.altitude.size() ? fl.altitude[k] : NAN);
      csv.AddRow(row);
    }
    csv.Close();
  }
  {
    study::CsvWriter csv(options.out_dir() / "width_sweep.csv",
                            {"width_mm", "quasi_static_yaw_rate_rad_s"});
    const int n = 41;
    for (int k = 0; k < n; ++k) {
      const double w = s.sweep_lo_mm + (s.sweep_hi_mm - s.sweep_lo_mm) * k / (n - 1);
      double rate = NAN;
      try {
        rate = QuasiStaticRate(vehicle, w, fit.drag, fit.swirl);
      } catch (const std::exception&) {
      }
      csv.AddRow({w, rate});
    }
    csv.Close();
  }
  study::FigureSpec yaw;
  yaw.file = "yaw_rate.png";
  yaw.csv = "yaw_rate.csv";
  for (double w : s.widths_mm) yaw.y.push_back("yaw_rate_" + Key(w) + "mm_rad_s");
  for (double w : s.widths_mm) yaw.y.push_back("paper_" + Key(w) + "mm_rad_s");
  yaw.title = "Yaw rate from take-off with anti-torque plates (lines: flown; flat: paper)";
  yaw.ylabel = "yaw rate [rad/s]";
  results.AddFigure(yaw);
  study::FigureSpec alt;
  alt.file = "altitude.png";
  alt.csv = "yaw_rate.csv";
  for (double w : s.widths_mm) alt.y.push_back("altitude_" + Key(w) + "mm_m");
  alt.title = "Altitude under the hover controller";
  alt.ylabel = "altitude [m]";
  results.AddFigure(alt);
  study::FigureSpec sweep;
  sweep.file = "width_sweep.png";
  sweep.csv = "width_sweep.csv";
  sweep.x = "width_mm";
  sweep.y = {"quasi_static_yaw_rate_rad_s"};
  sweep.title = "Steady yaw rate against plate width (fitted model, quasi-static)";
  results.AddFigure(sweep);

  results.Write(options.out_dir(), options.name(), options.seed());
  if (!options.quiet()) {
    std::printf("plates: C_D = %.4g, k_s = %.4g\n", fit.drag, fit.swirl);
    for (size_t i = 0; i < 3; ++i) {
      std::printf("  %4s mm: %6.2f rad/s (paper %5.2f, %+5.2f%%), spin-up %.2f s\n",
                  Key(s.widths_mm[i]).c_str(), flights[i].steady_rad_s, s.paper_rad_s[i],
                  Pct(flights[i].steady_rad_s, s.paper_rad_s[i]), flights[i].spin_up_s);
    }
    std::printf("  leave-one-out %s mm: %.2f rad/s (%+.2f%%); %s mm: %.2f rad/s\n",
                Key(s.widths_mm[1]).c_str(), loo_flight.steady_rad_s, loo_pct,
                Key(s.check_width_mm).c_str(), check.steady_rad_s);
  }
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, spinner::Spec(), spinner::Run);
}
