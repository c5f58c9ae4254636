// spinner-sweep's own cost per case: a sweep of N trivial cases (the study is /bin/true: it
// exits at once and writes nothing, so every case is "no results.json"; the runner's work is
// the same) against the bare fork/exec/wait of the same N processes. The difference per case
// is what spinner-sweep adds: the case's folder, its files, the poll loop, case.json and, for
// BM_SweepWithTables, sweep.csv and summary.json. Issue 14's goal: under 50 ms per case.
#include <filesystem>
#include <string>
#include <unistd.h>

#include <benchmark/benchmark.h>

#include "spinner/study/sweep/case_process.h"
#include "spinner/study/sweep/sweep_runner.h"
#include "spinner/study/sweep/sweep_tables.h"

namespace {

namespace fs = std::filesystem;
using namespace spinner::study::sweep;

constexpr int kCases = 50;

fs::path Scratch(const std::string& name) {
  const fs::path p = fs::temp_directory_path() / ("spinner_bench_sweep_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void BM_BareSpawn(benchmark::State& state) {
  const fs::path dir = Scratch("bare");
  for (auto _ : state) {
    for (int i = 0; i < kCases; ++i) {
      CaseProcess p = CaseProcess::Start("/bin/true", {}, dir / "out.txt", dir / "err.txt");
      p.Wait();
    }
  }
  state.counters["s_per_case"] =
      benchmark::Counter(kCases, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
  fs::remove_all(dir);
}

void Sweep(benchmark::State& state, bool tables) {
  const SweepSpec spec = SweepSpec::Parse("study: /bin/true\nseeds: {from: 1, count: " + std::to_string(kCases) +
                                              "}\nfigures: {y: y}\n", "bench");
  int round = 0;
  for (auto _ : state) {
    state.PauseTiming();
    const fs::path dir = Scratch("sweep" + std::to_string(round++));
    state.ResumeTiming();
    SweepRunner runner(spec, {dir, "/bin/true", 1, false, 0});
    const SweepRunStats stats = runner.Coordinate(nullptr);
    if (tables) WriteSweepTables(spec, runner.cases(), dir, "/bin/true", &stats);
    state.PauseTiming();
    fs::remove_all(dir);
    state.ResumeTiming();
  }
  state.counters["s_per_case"] =
      benchmark::Counter(kCases, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_Sweep(benchmark::State& state) { Sweep(state, false); }
void BM_SweepWithTables(benchmark::State& state) { Sweep(state, true); }

BENCHMARK(BM_BareSpawn)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();
BENCHMARK(BM_Sweep)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();
BENCHMARK(BM_SweepWithTables)->Unit(benchmark::kMillisecond)->Iterations(5)->UseRealTime();

}  // namespace

BENCHMARK_MAIN();
