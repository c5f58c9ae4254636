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
#include <chrono>
#include <cmath>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/study/config_values.h"
#include "spinner/study/csv_writer.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/results.h"
#include "examples/support/step_response.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/mass_spring_damper.h"
#include "spinner/systems/primitives/adder.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/gain.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/primitives/zero_order_hold.h"

namespace spinner {
namespace {

using study::Config;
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

double NonNegative(const study::Config& c, const std::string& key) {
  const double v = c.GetDouble(key);
  if (!(v >= 0.0)) c.ThrowInvalid(key, "must be >= 0");
  return v;
}

physics::MassSpringDamperParams PlantParams(const study::Config& c) {
  physics::MassSpringDamperParams p;
  p.mass_kg = study::Positive(c, "plant.mass_kg");
  p.stiffness_n_m = NonNegative(c, "plant.stiffness_n_m");
  p.damping_n_s_m = NonNegative(c, "plant.damping_n_s_m");
  return p;
}

void WriteLog(const std::filesystem::path& file, const systems::VectorLogRecord& log,
              const std::vector<std::string>& columns,
              const std::function<std::vector<double>(double, const Eigen::VectorXd&)>& row) {
  study::CsvWriter csv(file, columns);
  for (int k = 0; k < log.num_samples(); ++k) csv.AddRow(row(log.time(k), log.value(k)));
  csv.Close();
}

int Run(const study::StudyOptions& options) {
  const study::Config& config = options.config();
  study::Results results;

  // --- Open loop: the free response against the closed form. -------------------------
  physics::MassSpringDamperParams free = PlantParams(config);
  free.x0_m = config.GetDouble("open_loop.x0_m");
  free.v0_m_s = config.GetDouble("open_loop.v0_m_s");
  const double t_open = study::Positive(config, "open_loop.t_end_s");
  DiagramBuilder open_builder;
  auto* plant = open_builder.AddNamedSystem<physics::MassSpringDamper>("plant", free);
  auto* zero = open_builder.AddNamedSystem<systems::Constant>("no_force", Eigen::VectorXd::Zero(1));
  auto* open_log = open_builder.AddNamedSystem<systems::VectorLog>("log", 2);
  open_builder.Connect(zero->get_output_port(0), plant->get_input_port(0));
  open_builder.Connect(plant->get_output_port(0), open_log->get_input_port(0));
  auto open_loop = open_builder.Build();

  Simulator open_sim(*open_loop);
  open_sim.ResetIntegrator<systems::RungeKutta4Integrator>(study::Positive(config, "open_loop.step_s"));
  study::ProgressBar open_bar("open loop", t_open, !options.quiet());
  open_sim.set_monitor([&](const systems::Context& c) { open_bar.Update(c.get_time()); });
  const auto wall0 = std::chrono::steady_clock::now();
  open_sim.AdvanceTo(t_open);
  open_bar.Finish();
  const double open_wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  const auto& log = open_log->GetLog(open_loop->GetSubsystemContext(*open_log, open_sim.get_context()));
  double max_error = 0.0;
  for (int k = 0; k < log.num_samples(); ++k) {
    max_error = std::max(max_error, std::abs(log.value(k)[0] - plant->CalcFreeResponse(log.time(k))[0]));
  }
  WriteLog(options.out_dir() / "open_loop.csv", log, {"t", "x_m", "v_m_s", "x_analytic_m", "abs_error_m"},
           [&](double t, const Eigen::VectorXd& x) {
             const double exact = plant->CalcFreeResponse(t)[0];
             return std::vector<double>{t, x[0], x[1], exact, std::abs(x[0] - exact)};
           });
  results.Set("max_abs_error_vs_analytic", max_error);
  results.Set("open_loop.samples", log.num_samples());
  results.Set("open_loop.steps", open_sim.get_statistics().steps);
  results.Set("open_loop.rhs_evals", open_sim.get_integrator().statistics().rhs_evals);
  results.Set("open_loop.wall_s", open_wall);

  // --- Closed loop: a PD controller sampled at 100 Hz through a zero-order hold. -----
  physics::MassSpringDamperParams rest = PlantParams(config);
  const double kp = NonNegative(config, "closed_loop.kp_n_m");
  const double kd = NonNegative(config, "closed_loop.kd_n_s_m");
  const double r = config.GetDouble("closed_loop.setpoint_m");
  const double t_closed = study::Positive(config, "closed_loop.t_end_s");
  const double period = study::Positive(config, "closed_loop.control_period_s");
  Eigen::MatrixXd pd(1, 2);
  pd << -kp, -kd;

  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<physics::MassSpringDamper>("plant", rest);
  auto* hold = builder.AddNamedSystem<systems::ZeroOrderHold>("sampler", period, 2);
  auto* gains = builder.AddNamedSystem<systems::Gain>("pd", pd);
  auto* feedforward = builder.AddNamedSystem<systems::Constant>(
      "feedforward", Eigen::VectorXd::Constant(1, (rest.stiffness_n_m + kp) * r));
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
  sim.ResetIntegrator<systems::RungeKutta4Integrator>(study::Positive(config, "closed_loop.step_s"));
  study::ProgressBar bar("closed loop", t_closed, !options.quiet());
  sim.set_monitor([&](const systems::Context& c) { bar.Update(c.get_time()); });
  sim.AdvanceTo(t_closed);
  bar.Finish();

  const auto& state_log =
      closed_log->GetLog(closed_loop->GetSubsystemContext(*closed_log, sim.get_context()));
  const auto& force_log =
      force_log_sink->GetLog(closed_loop->GetSubsystemContext(*force_log_sink, sim.get_context()));
  std::vector<double> t(static_cast<size_t>(state_log.num_samples())), x(t.size());
  for (int k = 0; k < state_log.num_samples(); ++k) {
    t[static_cast<size_t>(k)] = state_log.time(k);
    x[static_cast<size_t>(k)] = state_log.value(k)[0];
  }
  const double band = study::Positive(config, "closed_loop.settling_band");
  results.Set("settling_time_s", examples::SettlingTime(t, x, r, band));
  results.Set("overshoot", examples::Overshoot(t, x, r));
  results.Set("closed_loop.final_position_m", x.back());
  results.Set("closed_loop.control_updates", sim.get_statistics().discrete_updates);
  results.Set("closed_loop.steps", sim.get_statistics().steps);
  {
    study::CsvWriter csv(options.out_dir() / "closed_loop.csv", {"t", "x_m", "v_m_s", "f_n", "setpoint_m"});
    for (int k = 0; k < state_log.num_samples(); ++k) {
      csv.AddRow({state_log.time(k), state_log.value(k)[0], state_log.value(k)[1],
                  force_log.value(k)[0], r});
    }
    csv.Close();
  }

  study::FigureSpec open_fig;
  open_fig.file = "open_loop.png";
  open_fig.csv = "open_loop.csv";
  open_fig.y = {"x_m", "x_analytic_m"};
  open_fig.title = "Open loop: RK4 against the closed form";
  open_fig.ylabel = "position [m]";
  results.AddFigure(open_fig);
  study::FigureSpec err_fig;
  err_fig.file = "open_loop_error.png";
  err_fig.csv = "open_loop.csv";
  err_fig.y = {"abs_error_m"};
  err_fig.title = "Open loop: |x - x_analytic|";
  err_fig.ylabel = "error [m]";
  err_fig.logy = true;
  results.AddFigure(err_fig);
  study::FigureSpec closed_fig;
  closed_fig.file = "closed_loop.png";
  closed_fig.csv = "closed_loop.csv";
  closed_fig.y = {"x_m", "setpoint_m"};
  closed_fig.title = "Closed loop: PD at 100 Hz through a zero-order hold";
  closed_fig.ylabel = "position [m]";
  results.AddFigure(closed_fig);

  results.Write(options.out_dir(), options.name(), options.seed());
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
