// bench_framework: the framework's overhead per block evaluation.
//
// A chain of K Gain blocks feeding an IntegratorBlock, in a loop
// (x -> Gain_1 -> ... -> Gain_K -> xdot), integrated by fixed-step RK4 through
// the Simulator. Each derivative evaluation pulls K gain outputs and the
// integrator's output and computes the integrator's derivative: K + 1 block
// evaluations, four times per RK4 step. Next to it, the same arithmetic as a
// hand-written loop. Counter `per_block_eval` is wall time per block
// evaluation (the goal is <= 20 ns).
#include <benchmark/benchmark.h>

#include <vector>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/gain.h"
#include "spinner/systems/primitives/integrator_block.h"

namespace spinner::systems {
namespace {

constexpr double kStep = 1e-4;
constexpr int kStepsPerIteration = 1000;

std::vector<double> ChainGains(int k) {
  std::vector<double> gains(static_cast<size_t>(k), 1.0);
  gains[0] = -0.5;  // xdot = -0.5 x: bounded over long runs
  return gains;
}

// CPU time per block evaluation and per RK4 step.
void ReportCounters(benchmark::State& state, int K) {
  const double steps = static_cast<double>(state.iterations()) * kStepsPerIteration;
  const auto per = benchmark::Counter::kIsRate | benchmark::Counter::kInvert;
  state.counters["per_block_eval"] = benchmark::Counter(steps * 4.0 * (K + 1), per);
  state.counters["per_step"] = benchmark::Counter(steps, per);
}

void BM_DiagramGainChainRk4(benchmark::State& state) {
  const int K = static_cast<int>(state.range(0));
  DiagramBuilder builder;
  auto* integrator = builder.AddSystem<IntegratorBlock>(Eigen::VectorXd::Constant(1, 1.0));
  const OutputPort* previous = &integrator->get_output_port(0);
  for (double g : ChainGains(K)) {
    auto* gain = builder.AddSystem<Gain>(g, 1);
    builder.Connect(*previous, gain->get_input_port(0));
    previous = &gain->get_output_port(0);
  }
  builder.Connect(*previous, integrator->get_input_port(0));
  auto diagram = builder.Build();
  Simulator simulator(*diagram);
  simulator.ResetIntegrator<RungeKutta4Integrator>(kStep);
  simulator.Initialize();
  double t = 0.0;
  for (auto _ : state) {
    t += kStepsPerIteration * kStep;
    simulator.AdvanceTo(t);
  }
  benchmark::DoNotOptimize(simulator.get_context().get_continuous_state_vector()[0]);
  ReportCounters(state, K);
}

// The same RK4 on the same chain, written by hand.
void BM_HandWrittenGainChainRk4(benchmark::State& state) {
  const int K = static_cast<int>(state.range(0));
  const std::vector<double> gains = ChainGains(K);
  auto f = [&gains](double x) {
    double y = x;
    for (double g : gains) y = g * y;
    return y;
  };
  double x = 1.0;
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) {
      const double k1 = f(x);
      const double k2 = f(x + 0.5 * kStep * k1);
      const double k3 = f(x + 0.5 * kStep * k2);
      const double k4 = f(x + kStep * k3);
      x += kStep / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    benchmark::DoNotOptimize(x);
  }
  ReportCounters(state, K);
}

BENCHMARK(BM_DiagramGainChainRk4)->Arg(3)->Arg(10)->Arg(100)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_HandWrittenGainChainRk4)->Arg(3)->Arg(10)->Arg(100)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace spinner::systems

BENCHMARK_MAIN();
