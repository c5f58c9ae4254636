// bench_minco: MINCO solve time per piece (optimization/minco.h).
//
// One Minco object, sized once by Reset(M), solves repeatedly for M pieces through random
// waypoints with random durations in [0.5, 2] s (Generate: fill the banded system, banded LU
// without pivoting, three right-hand sides, rescale to monomial coefficients). Nothing is
// allocated inside the loop. Counter `per_piece` is wall time per piece per solve; the anchor
// to compare with is GCOPTER's minimum-jerk MINCO (ZJU-FAST-Lab/GCOPTER).
#include <benchmark/benchmark.h>

#include <random>

#include <Eigen/Core>

#include "spinner/optimization/minco.h"

namespace spinner::optimization {
namespace {

void BM_MincoGenerate(benchmark::State& state) {
  const int s = static_cast<int>(state.range(0));
  const int m = static_cast<int>(state.range(1));
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-5.0, 5.0), t(0.5, 2.0);
  Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, s), tail = Eigen::Matrix3Xd::Zero(3, s);
  head.col(0) << u(rng), u(rng), u(rng);
  tail.col(0) << u(rng), u(rng), u(rng);
  Eigen::Matrix3Xd waypoints(3, m - 1);
  for (int i = 0; i + 1 < m; ++i) waypoints.col(i) << u(rng), u(rng), u(rng);
  Eigen::VectorXd durations(m);
  for (int i = 0; i < m; ++i) durations[i] = t(rng);
  Minco minco(s, m);
  for (auto _ : state) {
    minco.Generate(head, tail, waypoints, durations);
    benchmark::DoNotOptimize(minco.coefficients(m - 1)(0, 0));
    benchmark::ClobberMemory();
  }
  state.counters["per_piece"] =
      benchmark::Counter(static_cast<double>(state.iterations()) * m,
                         benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.SetLabel(s == 3 ? "minimum jerk" : "minimum snap");
}

BENCHMARK(BM_MincoGenerate)
    ->ArgNames({"s", "M"})
    ->ArgsProduct({{3, 4}, {10, 100, 1000}})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace spinner::optimization

BENCHMARK_MAIN();
