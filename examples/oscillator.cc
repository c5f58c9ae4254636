// spinner-oscillator: a damped mass-spring plant, first free (checked against
// its closed form), then under a discrete-time PD controller sampled through a
// ZeroOrderHold at 100 Hz.
//
//   open loop:    [Constant 0] --f--> [MassSpringDamper] --state--> [VectorLog]
//
//   closed loop:  [MassSpringDamper] --state--> [ZeroOrderHold 100 Hz] --> [Gain -kp -kd]
//                        ^                                                      |
//                        +------f------ [Adder] <-- [Constant (k + kp) r] ------+
//
// results.json: max_abs_error_vs_analytic (open loop, position, m),
// settling_time_s and overshoot (closed loop, 2% band around the set point).
#include <algorithm>
#include <chrono>
#include <cmath>

#include "examples/support/step_response.h"
#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/mass_spring_damper.h"
#include "spinner/study/csv_table.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/primitives/adder.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/gain.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/primitives/zero_order_hold.h"

namespace spinner {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;
using systems::DiagramBuilder;
using systems::Simulator;

const study::StudySpec kSpec{
    "oscillator",
    "A damped mass-spring plant: open loop against its closed form, then under a discrete PD "
    "controller through a 100 Hz zero-order hold.",
    R"(plant:
  mass_kg: 1.0
  stiffness_n_m: 39.47841760435743   # (2 pi)^2: 1 Hz undamped
  damping_n_s_m: 0.4
open_loop:
  x0_m: 1.0
  v0_m_s: 0.0
  t_end_s: 10.0
  step_s: 0.001
closed_loop:
  t_end_s: 5.0
  step_s: 0.001
  control_period_s: 0.01
  kp_n_m: 100.0
  kd_n_s_m: 12.0
  setpoint_m: 0.5
  settling_band: 0.02
)"};

// A run of `t_end_s` in steps of `step_s`: at least ten steps, at most ten million (the log
// keeps every one).
void VisitRun(study::Archive* a, const std::string& run, double* t_end_s, double* step_s) {
  a->Visit(run + ".t_end_s", t_end_s, Positive(1e3));
  a->Visit(run + ".step_s", step_s, Positive(0.1));
  a->Require({run + ".step_s", run + ".t_end_s"}, *step_s <= *t_end_s / 10 && *t_end_s / *step_s <= 1e7,
             "a run takes 10 to 1e7 steps: " + run + ".step_s must be in [" + run + ".t_end_s / 1e7, " +
                 run + ".t_end_s / 10]");
}

struct OscillatorConfig {
  physics::MassSpringDamperParams plant;
  double open_t_end_s = 0, open_step_s = 0;
  double closed_t_end_s = 0, closed_step_s = 0, period_s = 0, kp = 0, kd = 0, setpoint_m = 0, band = 0;

  void Serialize(study::Archive* a) {
    a->Visit("plant.mass_kg", &plant.mass_kg, Positive(1e3));
    a->Visit("plant.stiffness_n_m", &plant.stiffness_n_m, NonNegative(1e6));
    a->Visit("plant.damping_n_s_m", &plant.damping_n_s_m, NonNegative(1e4));
    a->Visit("open_loop.x0_m", &plant.x0_m, Between(-1e3, 1e3));
    a->Visit("open_loop.v0_m_s", &plant.v0_m_s, Between(-1e3, 1e3));
    VisitRun(a, "open_loop", &open_t_end_s, &open_step_s);
    VisitRun(a, "closed_loop", &closed_t_end_s, &closed_step_s);
    a->Visit("closed_loop.control_period_s", &period_s, Positive(1.0));
    a->Visit("closed_loop.kp_n_m", &kp, NonNegative(1e6));
    a->Visit("closed_loop.kd_n_s_m", &kd, NonNegative(1e4));
    a->Visit("closed_loop.setpoint_m", &setpoint_m, Between(-1e3, 1e3));
    a->Visit("closed_loop.settling_band", &band, study::Above(0.0, 1.0));
  }
};

void Run(const study::StudyOptions& options, const OscillatorConfig& c, study::Results* results) {
  // --- Open loop: the free response against the closed form. -------------------------
  DiagramBuilder open_builder;
  auto* plant = open_builder.AddNamedSystem<physics::MassSpringDamper>("plant", c.plant);
  auto* zero = open_builder.AddNamedSystem<systems::Constant>("no_force", Eigen::VectorXd::Zero(1));
  auto* open_log = open_builder.AddNamedSystem<systems::VectorLog>("log", 2);
  open_builder.Connect(zero->get_output_port(0), plant->get_input_port(0));
  open_builder.Connect(plant->get_output_port(0), open_log->get_input_port(0));
  auto open_loop = open_builder.Build();

  Simulator open_sim(*open_loop);
  open_sim.ResetIntegrator<systems::RungeKutta4Integrator>(c.open_step_s);
  study::ProgressBar open_bar("open loop", c.open_t_end_s, !options.quiet());
  open_sim.set_monitor([&](const systems::Context& context) { open_bar.Update(context.get_time()); });
  const auto wall0 = std::chrono::steady_clock::now();
  open_sim.AdvanceTo(c.open_t_end_s);
  open_bar.Finish();
  const double open_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const auto& log = open_log->GetLog(open_loop->GetSubsystemContext(*open_log, open_sim.get_context()));
  std::vector<double> t, x, v, exact, error;
  for (int k = 0; k < log.num_samples(); ++k) {
    t.push_back(log.time(k));
    x.push_back(log.value(k)[0]);
    v.push_back(log.value(k)[1]);
    exact.push_back(plant->CalcFreeResponse(log.time(k))[0]);
    error.push_back(std::abs(x.back() - exact.back()));
  }
  study::CsvTable open_csv;
  open_csv.Add("t", t);
  open_csv.Add("x_m", x);
  open_csv.Add("v_m_s", v);
  open_csv.Add("x_analytic_m", exact);
  open_csv.Add("abs_error_m", error);
  open_csv.Write(options.out_dir() / "open_loop.csv");
  results->Set("max_abs_error_vs_analytic", error.empty() ? 0.0 : *std::max_element(error.begin(), error.end()));
  results->Set("open_loop.samples", log.num_samples());
  results->Set("open_loop.steps", open_sim.get_statistics().steps);
  results->Set("open_loop.rhs_evals", open_sim.get_integrator().statistics().rhs_evals);
  results->Set("open_loop.wall_s", open_wall);

  // --- Closed loop: a PD controller sampled at 100 Hz through a zero-order hold. -----
  physics::MassSpringDamperParams rest = c.plant;
  rest.x0_m = rest.v0_m_s = 0.0;
  Eigen::MatrixXd pd(1, 2);
  pd << -c.kp, -c.kd;

  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<physics::MassSpringDamper>("plant", rest);
  auto* hold = builder.AddNamedSystem<systems::ZeroOrderHold>("sampler", c.period_s, 2);
  auto* gains = builder.AddNamedSystem<systems::Gain>("pd", pd);
  auto* feedforward = builder.AddNamedSystem<systems::Constant>(
      "feedforward", Eigen::VectorXd::Constant(1, (rest.stiffness_n_m + c.kp) * c.setpoint_m));
  auto* sum = builder.AddNamedSystem<systems::Adder>("sum", 2, 1);
  auto* closed_log = builder.AddNamedSystem<systems::VectorLog>("state_log", 2);
  auto* force_log_sink = builder.AddNamedSystem<systems::VectorLog>("force_log", 1);
  builder.Connect(body->get_output_port(0), hold->get_input_port(0));
  builder.Connect(hold->get_output_port(0), gains->get_input_port(0));
  builder.Connect(gains->get_output_port(0), sum->get_input_port(0));
  builder.Connect(feedforward->get_output_port(0), sum->get_input_port(1));
  builder.Connect(sum->get_output_port(0), body->get_input_port(0));
  builder.Connect(body->get_output_port(0), closed_log->get_input_port(0));
  builder.Connect(sum->get_output_port(0), force_log_sink->get_input_port(0));
  auto closed_loop = builder.Build();

  Simulator sim(*closed_loop);
  sim.ResetIntegrator<systems::RungeKutta4Integrator>(c.closed_step_s);
  study::ProgressBar bar("closed loop", c.closed_t_end_s, !options.quiet());
  sim.set_monitor([&](const systems::Context& context) { bar.Update(context.get_time()); });
  sim.AdvanceTo(c.closed_t_end_s);
  bar.Finish();

  const auto& state_log = closed_log->GetLog(closed_loop->GetSubsystemContext(*closed_log, sim.get_context()));
  const auto& force_log =
      force_log_sink->GetLog(closed_loop->GetSubsystemContext(*force_log_sink, sim.get_context()));
  std::vector<double> tc, xc, vc, f;
  for (int k = 0; k < state_log.num_samples(); ++k) {
    tc.push_back(state_log.time(k));
    xc.push_back(state_log.value(k)[0]);
    vc.push_back(state_log.value(k)[1]);
    f.push_back(force_log.value(k)[0]);
  }
  results->Set("settling_time_s", examples::SettlingTime(tc, xc, c.setpoint_m, c.band));
  results->Set("overshoot", examples::Overshoot(tc, xc, c.setpoint_m));
  results->Set("closed_loop.final_position_m", xc.back());
  results->Set("closed_loop.control_updates", sim.get_statistics().discrete_updates);
  results->Set("closed_loop.steps", sim.get_statistics().steps);
  study::CsvTable closed_csv;
  closed_csv.Add("t", tc);
  closed_csv.Add("x_m", xc);
  closed_csv.Add("v_m_s", vc);
  closed_csv.Add("f_n", f);
  closed_csv.AddConstant("setpoint_m", c.setpoint_m);
  closed_csv.Write(options.out_dir() / "closed_loop.csv");

  results->AddFigure({"open_loop.png", "open_loop.csv", "t", {"x_m", "x_analytic_m"},
                      "Open loop: RK4 against the closed form", "", "position [m]"});
  results->AddFigure({"open_loop_error.png", "open_loop.csv", "t", {"abs_error_m"},
                      "Open loop: |x - x_analytic|", "", "error [m]", false, true});
  results->AddFigure({"closed_loop.png", "closed_loop.csv", "t", {"x_m", "setpoint_m"},
                      "Closed loop: PD at 100 Hz through a zero-order hold", "", "position [m]"});
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
