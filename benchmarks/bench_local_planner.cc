// bench_local_planner: one replan of the receding-horizon planner (PlanTowards,
// systems/planning/local_planner.h: local goal, A* on the map, shortcut, MINCO back end) on the
// onboard map's defaults (0.2 m voxels, 40 x 40 x 10 m window, 0.35 m inflation).
//
// The world: a forest of vertical trunks (radius 0.1-0.3 m, 4 m tall, uniform at the given
// density over 40 x 40 m) on a flat ground, its surfaces sampled every 5 cm into the map (one
// frame from 1.5 m above the middle: every surface observed, so the plans see the whole
// forest). Plans: 64 starts at 1.2 m, each moving at 1.5 m/s in a random direction within 45
// deg of +x with the 2 m ahead of it free of the inflated trunks (a state the vehicle can be in
// after an earlier collision-free plan; its stopping distance at 3 m/s^2 is 0.4 m), towards a
// goal 30 m along +x (beyond the 10 m horizon). Each iteration is one plan, cycling through
// the starts.
//   BM_Replan/density_per_100m2   counters: median_ms, p99_ms, max_ms (wall per plan, over
//                                 the benchmark's iterations), ok (fraction that planned),
//                                 expansions (mean A* expansions)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/mapping/occupancy_map.h"
#include "spinner/systems/planning/local_planner.h"

namespace spinner::systems::planning {
namespace {

using mapping::OccupancyMap;

struct Forest {
  std::vector<Eigen::Vector3d> trunks;  // x, y, radius
  OccupancyMap map;
  std::vector<Eigen::Matrix3Xd> heads;

  explicit Forest(double density) : map(mapping::OccupancyMapParams()) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-20.0, 20.0), r(0.1, 0.3);
    const int n = static_cast<int>(std::lround(density * 40.0 * 40.0));
    for (int i = 0; i < n; ++i) trunks.emplace_back(u(rng), u(rng), r(rng));
    std::vector<Eigen::Vector3f> points;
    for (const Eigen::Vector3d& t : trunks) {
      const int m = std::max(8, static_cast<int>(2 * M_PI * t.z() / 0.05));
      for (int k = 0; k < m; ++k) {
        const double a = 2 * M_PI * k / m;
        for (double z = 0.0; z <= 4.0; z += 0.05) {
          points.emplace_back(float(t.x() + t.z() * std::cos(a)), float(t.y() + t.z() * std::sin(a)), float(z));
        }
      }
    }
    for (double x = -19.9; x < 20; x += 0.1) {
      for (double y = -19.9; y < 20; y += 0.1) points.emplace_back(float(x), float(y), 0.0f);
    }
    const Eigen::Vector3d origin(0, 0, 1.5);
    map.Recenter(origin);
    map.InsertFrame(origin, points);
    map.InsertFrame(origin, points);
    std::uniform_real_distribution<double> s(-8.0, 0.0), angle(-M_PI / 4, M_PI / 4);
    while (heads.size() < 64) {
      const Eigen::Vector3d p(s(rng), s(rng) + 4.0, 1.2);
      const double a = angle(rng);
      const Eigen::Vector3d dir(std::cos(a), std::sin(a), 0.0);
      bool clear = true;
      for (double d = 0.0; d <= 2.0 && clear; d += 0.05) clear = !map.IsOccupiedInflated(p + d * dir);
      if (!clear) continue;
      Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, 4);
      head.col(0) = p;
      head.col(1) = 1.5 * dir;
      heads.push_back(head);
    }
  }
};

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[static_cast<std::size_t>(std::min<double>(v.size() - 1, std::floor(q * (v.size() - 1) + 0.5)))];
}

void BM_Replan(benchmark::State& state) {
  static Forest* forests[4] = {};
  const int density_index = static_cast<int>(state.range(0)) / 5 - 1;  // 5, 10, 15 per 100 m^2
  if (forests[density_index] == nullptr) forests[density_index] = new Forest(state.range(0) / 100.0);
  const Forest& forest = *forests[density_index];
  const LocalPlannerParams params;
  PathSearch search(params.search);
  LocalTrajectoryOptimizer optimizer(params.trajectory);
  std::vector<double> ms;
  double ok = 0, expansions = 0;
  std::size_t i = 0;
  for (auto _ : state) {
    const Eigen::Matrix3Xd& head = forest.heads[i++ % forest.heads.size()];
    const Eigen::Vector3d goal = head.col(0) + Eigen::Vector3d(30.0, 0.0, 0.0);
    const auto t0 = std::chrono::steady_clock::now();
    const LocalPlanResult r = PlanTowards(forest.map, head, goal, params, &search, &optimizer);
    ms.push_back(std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count());
    benchmark::DoNotOptimize(r);
    ok += r.ok;
    expansions += r.expansions;
  }
  state.counters["median_ms"] = Percentile(ms, 0.5);
  state.counters["p99_ms"] = Percentile(ms, 0.99);
  state.counters["max_ms"] = *std::max_element(ms.begin(), ms.end());
  state.counters["ok"] = ok / static_cast<double>(ms.size());
  state.counters["expansions"] = expansions / static_cast<double>(ms.size());
}
BENCHMARK(BM_Replan)->Arg(5)->Arg(10)->Arg(15)->Unit(benchmark::kMillisecond)->MinTime(2.0);

}  // namespace
}  // namespace spinner::systems::planning

BENCHMARK_MAIN();
