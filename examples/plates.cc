// spinner-plates: the anti-torque plate study (paper Sec. IV-A and its plate figure). SPINNER
// takes off from the ground, hovers at 1 m under the hover controller, and spins up until the
// plates' aerodynamic yaw damping balances the rotors' net drag torque; with plates of 20, 30
// and 40 mm the paper measured 15.2, 9.3 and 5.4 rad/s.
//
//   [Constant p_ref] --> [HoverController] --rpm_cmd--> [SpinnerPlant] --state--+--> [VectorLog]
//                               ^                          ^ wind               |
//                               +------------ state -------|--------------------+
//                                          [Constant 0] ---+   (examples/support/spinner_hover.h)
// 1. Fit the plate model's two coefficients (the crossflow drag coefficient C_D and the swirl
//    ratio k_s) so that the plant's quasi-static steady yaw rate matches the paper at 20, 30
//    and 40 mm (examples/support/plate_fit.h); and again on 20 and 40 mm only (leave one out).
// 2. Fly each width from the ground with the fitted coefficients; the steady yaw rate is the
//    mean over the last steady_window_s, the spin-up time runs from lift-off to the first time
//    the yaw rate reaches spin_up_fraction of it. Fly 30 mm with the leave-one-out fit, 25 mm
//    with the full one.
// results.json: yaw_rate_rad_s {"20", "30", "40"} (flown, steady mean), paper_yaw_rate_rad_s, fit
// (coefficients, meaning, iterations, convergence), leave_one_out_pct (|error| of the 30 mm
// rate flown with the 20/40 mm fit), spin_up_time_s, check_25mm.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

#include "examples/support/plate_fit.h"
#include "examples/support/spinner_config.h"
#include "examples/support/spin_up.h"
#include "examples/support/spinner_hover.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/study/csv_table.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using physics::SpinnerParams;
using study::NonNegative;
using study::Positive;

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

const study::StudySpec kSpec{
    "plates",
    "Anti-torque plates of 20, 30 and 40 mm (paper Sec. IV-A): fit the plate model's two coefficients to the paper's "
    "hover yaw rates, fly each width from take-off to a steady spin, check a leave-one-out prediction and 25 mm.",
    std::string(physics::DefaultSpinnerYaml()) + kStudyYaml};

struct PlatesConfig {
  SpinnerParams vehicle;
  std::vector<double> widths_mm, paper_rad_s, sweep_mm;
  double check_width_mm = 0, altitude_m = 0, duration_s = 0, window_s = 0, fraction = 0, sample_s = 0;
  bool fit = true;
  examples::IntegratorChoice integrator;
  systems::HoverControllerParams control;

  void Serialize(study::Archive* a) {
    examples::VisitSpinner(a, &vehicle);
    study::Archive s = a->Sub("study");
    const study::Range plate{0.0, examples::MaxPlateWidthMm(vehicle), true, true};
    s.Visit("widths_mm", &widths_mm, plate, study::Exactly(3));
    s.Require("widths_mm", widths_mm[0] < widths_mm[1] && widths_mm[1] < widths_mm[2], "must be increasing");
    s.Visit("paper_yaw_rate_rad_s", &paper_rad_s, Positive(100.0), study::Exactly(3));
    s.Visit("check_width_mm", &check_width_mm, plate);
    s.Visit("fit", &fit);
    s.Visit("hover_altitude_m", &altitude_m, Positive(100.0));
    s.Visit("duration_s", &duration_s, Positive(1e3));
    s.Visit("steady_window_s", &window_s, Positive(1e3));
    s.Require({"steady_window_s", "duration_s"}, window_s < duration_s, "steady_window_s must be below duration_s");
    s.Visit("spin_up_fraction", &fraction, study::Range{0.0, 1.0, true, true});
    s.Visit("sample_period_s", &sample_s, Positive(1.0));
    s.Require({"sample_period_s", "steady_window_s"}, sample_s <= window_s / 10, "10 samples in the window at least");
    integrator.Serialize(&s);  // integrator, rtol
    s.Visit("sweep_widths_mm", &sweep_mm, Positive(1e3), study::Exactly(2));
    s.Require("sweep_widths_mm", sweep_mm[0] < sweep_mm[1], "needs [lo, hi] with lo < hi");
    examples::VisitHoverController(a, "controller", &control);
  }
};

struct Flight {
  std::vector<double> t, yaw_rate, altitude;
  examples::SpinUp spin{};
  double wall_s = 0;
  long long steps = 0, rhs_evals = 0;
};

Flight Fly(const SpinnerParams& vehicle, const PlatesConfig& c, const std::string& label, bool progress) {
  systems::DiagramBuilder builder;
  const examples::SpinnerHoverSystems hover =
      examples::AddSpinnerHover(&builder, vehicle, c.control, Eigen::Vector3d(0.0, 0.0, c.altitude_m));
  auto* log = builder.AddNamedSystem<systems::VectorLog>(
      "log", spinner::vehicle::BodyState::kSize,
      systems::VectorLogOptions{c.sample_s, 0.0, static_cast<int>(c.duration_s / c.sample_s) + 2});
  builder.Connect(hover.plant->get_state_output_port(), log->get_input_port(0));
  auto diagram = builder.Build();

  systems::Simulator sim(*diagram);
  hover.plant->SetRestingOnGround(&diagram->GetMutableSubsystemContext(*hover.plant, &sim.get_mutable_context()),
                                  0.0, 0.0, 0.0);
  sim.set_integrator(systems::MakeIntegrator(c.integrator.name, c.integrator.config));
  study::ProgressBar bar(label, c.duration_s, progress);
  sim.set_monitor([&](const systems::Context& context) { bar.Update(context.get_time()); });
  const auto wall0 = std::chrono::steady_clock::now();
  sim.AdvanceTo(c.duration_s + 0.5 * c.sample_s);  // the sample at duration_s included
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
  // Lift-off: the feet 5 mm clear of the ground.
  f.spin = examples::CalcSpinUp(f.t, f.yaw_rate, f.altitude, c.duration_s, c.window_s, c.fraction,
                                vehicle.gear_height_m + 0.005);
  return f;
}

std::string Key(double width_mm) {
  char buffer[32];
  std::snprintf(buffer, sizeof buffer, "%g", width_mm);
  return buffer;
}

double Pct(double value, double reference) { return 100.0 * (value - reference) / reference; }

void Run(const study::StudyOptions& options, const PlatesConfig& c, study::Results* results) {
  const SpinnerParams& v = c.vehicle;
  const bool progress = !options.quiet();
  const auto wall0 = std::chrono::steady_clock::now();
  const std::vector<std::string> keys{Key(c.widths_mm[0]), Key(c.widths_mm[1]), Key(c.widths_mm[2])};
  // 1. The fit (quasi-static balance of the plant), on all three widths and leaving 30 out.
  examples::PlateFit fit{v.plate.crossflow_drag_coeff, v.plate.swirl_ratio, 0, false, "not fitted", {}}, loo = fit;
  if (c.fit) {
    fit = examples::FitPlates(v, c.widths_mm, c.paper_rad_s, fit.drag, fit.swirl);
    const std::vector<double> ends{c.widths_mm[0], c.widths_mm[2]}, ends_paper{c.paper_rad_s[0], c.paper_rad_s[2]};
    loo = examples::FitPlates(v, ends, ends_paper, fit.drag, fit.swirl);  // from the full fit
  } else {
    for (double w : c.widths_mm) fit.model_rad_s.push_back(examples::QuasiStaticRate(v, w, fit.drag, fit.swirl));
  }
  // 2. Fly.
  std::vector<Flight> flights;
  for (double w : c.widths_mm) {
    flights.push_back(Fly(examples::WithPlate(v, w, fit.drag, fit.swirl), c, "plates " + Key(w) + " mm", progress));
  }
  const double w_loo = c.widths_mm[1];
  const Flight loo_flight = Fly(examples::WithPlate(v, w_loo, loo.drag, loo.swirl), c,
                                "leave-one-out " + Key(w_loo) + " mm", progress);
  const Flight check = Fly(examples::WithPlate(v, c.check_width_mm, fit.drag, fit.swirl), c,
                           "plates " + Key(c.check_width_mm) + " mm", progress);

  // --- results.json -------------------------------------------------------------------------
  for (size_t i = 0; i < 3; ++i) {  // yaw_rate_rad_s {"20", "30", "40"}, paper_..., error_pct
    results->Set("yaw_rate_rad_s." + keys[i], flights[i].spin.steady_rad_s);
    results->Set("paper_yaw_rate_rad_s." + keys[i], c.paper_rad_s[i]);
    results->Set("error_pct." + keys[i], Pct(flights[i].spin.steady_rad_s, c.paper_rad_s[i]));
  }
  examples::SetPlateFitResults(results, v, fit, loo, keys, w_loo, c.fit);
  const double loo_pct = Pct(loo_flight.spin.steady_rad_s, c.paper_rad_s[1]);
  results->Set("leave_one_out_pct", std::abs(loo_pct));
  results->Set("leave_one_out.width_mm", w_loo);
  results->Set("leave_one_out.yaw_rate_rad_s", loo_flight.spin.steady_rad_s);
  results->Set("leave_one_out.signed_pct", loo_pct);
  for (size_t i = 0; i < 3; ++i) {
    results->Set("spin_up_time_s." + keys[i], flights[i].spin.spin_up_s);
    results->Set("takeoff_time_s." + keys[i], flights[i].spin.takeoff_s);
  }
  results->Set("check_25mm.width_mm", c.check_width_mm);
  results->Set("check_25mm.yaw_rate_rad_s", check.spin.steady_rad_s);
  const double lo = std::min(flights[0].spin.steady_rad_s, flights[1].spin.steady_rad_s);
  const double hi = std::max(flights[0].spin.steady_rad_s, flights[1].spin.steady_rad_s);
  results->Set("check_25mm.between_20_and_30", check.spin.steady_rad_s > lo && check.spin.steady_rad_s < hi);
  for (size_t i = 0; i < 3; ++i) {
    const std::string k = "flights." + keys[i];
    results->Set(k + ".steady_std_rad_s", flights[i].spin.steady_std);
    results->Set(k + ".final_altitude_m", flights[i].altitude.back());
    results->Set(k + ".steps", flights[i].steps);
    results->Set(k + ".rhs_evals", flights[i].rhs_evals);
    results->Set(k + ".wall_s", flights[i].wall_s);
  }
  results->Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());

  // --- CSV and figures --------------------------------------------------------------------------
  study::CsvTable yaw, sweep;
  yaw.Add("t", flights[0].t);
  std::vector<std::string> rate, altitude;  // the columns of the two figures
  for (size_t i = 0; i < 3; ++i) yaw.Add(rate.emplace_back("yaw_rate_" + keys[i] + "mm_rad_s"), flights[i].yaw_rate);
  for (size_t i = 0; i < 3; ++i) yaw.AddConstant(rate.emplace_back("paper_" + keys[i] + "mm_rad_s"), c.paper_rad_s[i]);
  for (size_t i = 0; i < 3; ++i) yaw.Add(altitude.emplace_back("altitude_" + keys[i] + "mm_m"), flights[i].altitude);
  yaw.Write(options.out_dir() / "yaw_rate.csv");
  const auto swept = examples::SweepWidths(v, c.sweep_mm[0], c.sweep_mm[1], 41, fit.drag, fit.swirl);
  sweep.Add("width_mm", swept[0]);
  sweep.Add("quasi_static_yaw_rate_rad_s", swept[1]);
  sweep.Write(options.out_dir() / "width_sweep.csv");
  results->AddFigure({"yaw_rate.png", "yaw_rate.csv", "t", rate,
                      "Yaw rate from take-off with anti-torque plates (lines: flown; flat: paper)", "",
                      "yaw rate [rad/s]"});
  results->AddFigure({"altitude.png", "yaw_rate.csv", "t", altitude, "Altitude under the hover controller",
                      "", "altitude [m]"});
  results->AddFigure({"width_sweep.png", "width_sweep.csv", "width_mm", {"quasi_static_yaw_rate_rad_s"},
                      "Steady yaw rate against plate width (fitted model, quasi-static)", "", ""});
  if (options.quiet()) return;
  std::printf("plates: C_D = %.4g, k_s = %.4g\n", fit.drag, fit.swirl);
  for (size_t i = 0; i < 3; ++i) {
    std::printf("  %4s mm: %6.2f rad/s (paper %5.2f, %+5.2f%%), spin-up %.2f s\n", keys[i].c_str(),
                flights[i].spin.steady_rad_s, c.paper_rad_s[i], Pct(flights[i].spin.steady_rad_s, c.paper_rad_s[i]),
                flights[i].spin.spin_up_s);
  }
  std::printf("  leave-one-out %s mm: %.2f rad/s (%+.2f%%); %s mm: %.2f rad/s\n", Key(w_loo).c_str(),
              loo_flight.spin.steady_rad_s, loo_pct, Key(c.check_width_mm).c_str(), check.spin.steady_rad_s);
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
