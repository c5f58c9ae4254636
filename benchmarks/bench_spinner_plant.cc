// bench_spinner_plant: the cost of the SPINNER plant.
//
// BM_SpinnerRhs            one derivative evaluation (Simbody realize through
//                          Acceleration + rotors, aerodynamics, plates, ground),
//                          at a hovering, spinning state; counter per_eval (wall time per evaluation).
// BM_SpinnerRhsPaperModel  the same with every extra off (Eqs. 2-6 only).
// BM_SpinnerHover/<method> the plant alone hovering for 10 s of simulated time:
//                          trimmed rotor speeds held constant, spinning at the
//                          quasi-static steady yaw rate of the default (30 mm)
//                          plates, through the Simulator with rtol 1e-6.
//                          Counters: real_time_factor (simulated s per wall s),
//                          steps and rhs_evals per simulated second.
#include <benchmark/benchmark.h>

#include <chrono>
#include <memory>
#include <string>

#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/spinner_plant.h"

namespace spinner::physics {
namespace {

constexpr double kHoverSeconds = 10.0;

struct Hover {
  std::unique_ptr<SpinnerPlant> plant;
  double yaw_rate = 0.0;
  Eigen::Vector3d rpm;
};

const Hover& DefaultHover() {
  static const Hover hover = [] {
    Hover h;
    h.plant = std::make_unique<SpinnerPlant>(DefaultSpinnerParams());
    h.yaw_rate = h.plant->CalcSteadyYawRate();
    h.rpm = h.plant->CalcHoverTrimRpm(h.yaw_rate);
    return h;
  }();
  return hover;
}

std::unique_ptr<systems::Context> HoverContext(const SpinnerPlant& plant, double yaw_rate,
                                               const Eigen::Vector3d& rpm) {
  auto context = plant.CreateDefaultContext();
  SpinnerState s;
  s.p_W = Eigen::Vector3d(0.0, 0.0, 1.0);
  s.w_B = Eigen::Vector3d(0.0, 0.0, yaw_rate);
  s.rotor_rpm = rpm;
  plant.SetSpinnerState(context.get(), s);
  plant.get_rpm_cmd_input_port().FixValue(context.get(), rpm);
  plant.get_wind_input_port().FixValue(context.get(), Eigen::Vector3d::Zero());
  return context;
}

void Rhs(benchmark::State& state, const SpinnerPlant& plant, double yaw_rate,
         const Eigen::Vector3d& rpm) {
  auto context = HoverContext(plant, yaw_rate, rpm);
  Eigen::VectorXd buffer(plant.num_continuous_states());
  systems::ContinuousState derivatives(buffer.data(), plant.num_q(), plant.num_v(), 0);
  double t = 0.0;
  for (auto _ : state) {
    t += 1e-6;
    context->SetTime(t);  // a new time: nothing cached
    plant.CalcTimeDerivatives(*context, &derivatives);
    benchmark::DoNotOptimize(buffer.data());
  }
  state.counters["per_eval"] = benchmark::Counter(
      static_cast<double>(state.iterations()),
      benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
}

void BM_SpinnerRhs(benchmark::State& state) {
  const Hover& h = DefaultHover();
  Rhs(state, *h.plant, h.yaw_rate, h.rpm);
}
BENCHMARK(BM_SpinnerRhs)->Unit(benchmark::kMicrosecond);

void BM_SpinnerRhsPaperModel(benchmark::State& state) {
  SpinnerParams p = DefaultSpinnerParams();
  p.rotor_drag = p.inflow_correction = p.plates_enabled = p.ground_enabled = false;
  p.rotor_gyroscopics = false;
  const SpinnerPlant plant(p);
  Rhs(state, plant, 9.3, p.CalcHoverRpm());
}
BENCHMARK(BM_SpinnerRhsPaperModel)->Unit(benchmark::kMicrosecond);

void BM_SpinnerHover(benchmark::State& state, const std::string& method) {
  const Hover& h = DefaultHover();
  systems::IntegratorConfig config;
  config.step = 1e-3;
  config.variable.rtol = 1e-6;
  config.variable.atol = 1e-6;
  double wall = 0.0;
  long long steps = 0, evals = 0;
  for (auto _ : state) {
    systems::Simulator sim(*h.plant, HoverContext(*h.plant, h.yaw_rate, h.rpm));
    sim.set_integrator(systems::MakeIntegrator(method, config));
    sim.Initialize();
    const auto start = std::chrono::steady_clock::now();
    sim.AdvanceTo(kHoverSeconds);
    wall += std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    steps += sim.get_integrator().statistics().steps;
    evals += sim.get_integrator().statistics().rhs_evals;
    const SpinnerState s = h.plant->GetSpinnerState(sim.get_context());
    if (std::abs(s.w_B.z() - h.yaw_rate) > 0.01 || std::abs(s.p_W.z() - 1.0) > 0.01) {
      state.SkipWithError("the hover drifted: not an equilibrium");
    }
  }
  const double runs = static_cast<double>(state.iterations());
  state.counters["real_time_factor"] = runs * kHoverSeconds / wall;
  state.counters["steps_per_s"] = static_cast<double>(steps) / (runs * kHoverSeconds);
  state.counters["rhs_evals_per_s"] = static_cast<double>(evals) / (runs * kHoverSeconds);
}
BENCHMARK_CAPTURE(BM_SpinnerHover, arkode_dp, std::string("arkode-dp"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SpinnerHover, arkode_verner, std::string("arkode-verner"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SpinnerHover, arkode_bs, std::string("arkode-bs"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SpinnerHover, arkode_erk, std::string("arkode-erk"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SpinnerHover, cvode_adams, std::string("cvode-adams"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SpinnerHover, cvode_bdf, std::string("cvode-bdf"))->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_SpinnerHover, rk4_1ms, std::string("rk4"))->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spinner::physics

BENCHMARK_MAIN();
