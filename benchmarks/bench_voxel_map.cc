// bench_voxel_map: VoxelMap (systems/estimators/voxel_map.h) and FitPlane
// (plane_fit.h) at the LiDAR-inertial odometry's sizes.
//
// The map: a synthetic garage in the odometry's world frame (origin at the
// IMU's start, 0.3 m above the floor): 45 x 40 m, floor z = -0.3, ceiling 2.6 m
// above it, four walls, 0.6 m square pillars every 8 m; 1.2M surface samples
// (noise 1 cm, fixed seed) downsampled at 0.2 m to ~105k points. Queries are surface
// samples displaced by 5 cm (a scan point under a slightly wrong pose, the
// LIO's case) or, for BM_NearestFreeSpace, uniform in the garage's volume.
//   BM_Nearest/voxel_cm     k = 5, max 1 m, per query, for several voxel sizes (the default's choice)
//   BM_NearestLatency       the same at the default voxel, each query timed: p50 and p99 counters
//   BM_InsertFrame          a 3k-point frame into the full map (steady state: mostly duplicates)
//   BM_InsertFrameEmpty     a 3k-point frame into an empty map (every voxel and array allocated)
//   BM_RemoveOutside        RemoveOutside(30 m) on the full map when nothing is outside (per-frame cost)
//   BM_FitPlane             five neighbours from the map
//   BM_FrameIteration       3k x (Nearest k = 5 + FitPlane): the map's share of one filter iteration
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/estimators/plane_fit.h"
#include "spinner/systems/estimators/voxel_map.h"

namespace spinner::systems::estimators {
namespace {

using Points = std::vector<Eigen::Vector3f>;

/// n random points on the garage's surfaces, area-weighted, with normal noise sigma_m.
Points GarageSamples(int n, double sigma_m, std::mt19937* rng) {
  constexpr double kX = 45.0, kY = 40.0, kH = 2.6, kPillar = 0.6, kPitch = 8.0;
  const Eigen::Vector3d origin(-2.9, -3.1, -0.3);  // the garage's corner in the world frame
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::normal_distribution<double> e(0.0, sigma_m);
  const double floor_area = kX * kY, wall_area = 2.0 * (kX + kY) * kH;
  const int pillars_x = static_cast<int>(kX / kPitch), pillars_y = static_cast<int>(kY / kPitch);
  const double pillar_area = pillars_x * pillars_y * 4.0 * kPillar * kH;
  const double total = 2.0 * floor_area + wall_area + pillar_area;
  Points out;
  out.reserve(n);
  for (int i = 0; i < n; ++i) {
    const double pick = u(*rng) * total;
    Eigen::Vector3d p;
    if (pick < 2.0 * floor_area) {
      p = {kX * u(*rng), kY * u(*rng), (pick < floor_area ? 0.0 : kH) + e(*rng)};
    } else if (pick < 2.0 * floor_area + wall_area) {
      const double s = u(*rng) * 2.0 * (kX + kY), z = kH * u(*rng);
      if (s < kX) p = {s, e(*rng), z};
      else if (s < 2.0 * kX) p = {s - kX, kY + e(*rng), z};
      else if (s < 2.0 * kX + kY) p = {e(*rng), s - 2.0 * kX, z};
      else p = {kX + e(*rng), s - 2.0 * kX - kY, z};
    } else {
      const int k = static_cast<int>(u(*rng) * pillars_x * pillars_y);
      const double cx = kPitch * (k % pillars_x + 1), cy = kPitch * (k / pillars_x + 1), h = kPillar / 2.0;
      const double along = kPillar * (u(*rng) - 0.5), z = kH * u(*rng), side = u(*rng) < 0.5 ? -h : h;
      p = u(*rng) < 0.5 ? Eigen::Vector3d(cx + side + e(*rng), cy + along, z)
                        : Eigen::Vector3d(cx + along, cy + side + e(*rng), z);
    }
    out.push_back((p + origin).cast<float>());
  }
  return out;
}

const Points& Samples() {
  static const Points samples = [] {
    std::mt19937 rng(42);
    return GarageSamples(1'200'000, 0.01, &rng);
  }();
  return samples;
}

VoxelMap GarageMap(double voxel_size_m) {
  VoxelMap map({0.2, voxel_size_m, 2'000'000});
  map.Insert(Samples().data(), static_cast<int>(Samples().size()));
  return map;
}

Points Queries(int n, double displacement_m, unsigned seed) {
  std::mt19937 rng(seed);
  Points q = GarageSamples(n, 0.01, &rng);
  std::normal_distribution<float> e(0.0f, static_cast<float>(displacement_m));
  for (Eigen::Vector3f& p : q) p += Eigen::Vector3f(e(rng), e(rng), e(rng));
  return q;
}

void SetMapCounters(benchmark::State& state, const VoxelMap& map) {
  state.counters["points"] = static_cast<double>(map.size());
  state.counters["voxels"] = static_cast<double>(map.stats().voxels);
  state.counters["B_per_point"] = static_cast<double>(map.memory_bytes()) / static_cast<double>(map.size());
}

void BM_Nearest(benchmark::State& state) {
  const VoxelMap map = GarageMap(0.01 * static_cast<double>(state.range(0)));
  const Points queries = Queries(1 << 14, 0.05, 1);
  MapNeighbor out[5];
  std::size_t i = 0, found = 0;
  for (auto _ : state) {
    found += map.Nearest(queries[i++ & (queries.size() - 1)], 5, 1.0f, out);
    benchmark::DoNotOptimize(out[0]);
  }
  SetMapCounters(state, map);
  state.counters["found"] = static_cast<double>(found) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_Nearest)
    ->ArgName("voxel_cm")
    ->DenseRange(20, 60, 20)
    ->Arg(100)
    ->Arg(160)
    ->Arg(200)
    ->Unit(benchmark::kNanosecond);

void BM_NearestFreeSpace(benchmark::State& state) {
  const VoxelMap map = GarageMap(1.0);
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> x(-2.9f, 42.1f), y(-3.1f, 36.9f), z(-0.3f, 2.3f);
  Points queries(1 << 14);
  for (Eigen::Vector3f& q : queries) q = {x(rng), y(rng), z(rng)};
  MapNeighbor out[5];
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(map.Nearest(queries[i++ & (queries.size() - 1)], 5, 1.0f, out));
  }
}
BENCHMARK(BM_NearestFreeSpace)->Unit(benchmark::kNanosecond);

void BM_NearestLatency(benchmark::State& state) {
  const VoxelMap map = GarageMap(1.0);
  const Points queries = Queries(1 << 14, 0.05, 2);
  MapNeighbor out[5];
  std::vector<double> ns;
  ns.reserve(1 << 22);
  std::size_t i = 0;
  for (auto _ : state) {
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(map.Nearest(queries[i++ & (queries.size() - 1)], 5, 1.0f, out));
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  std::sort(ns.begin(), ns.end());
  state.counters["p50_ns"] = ns[ns.size() / 2];
  state.counters["p99_ns"] = ns[ns.size() * 99 / 100];
}
BENCHMARK(BM_NearestLatency)->Unit(benchmark::kNanosecond);

std::vector<Points> Frames(int count, int size) {
  std::vector<Points> frames;
  for (int f = 0; f < count; ++f) frames.push_back(Queries(size, 0.02, 100 + f));
  return frames;
}

void BM_InsertFrame(benchmark::State& state) {
  VoxelMap map = GarageMap(1.0);
  const std::vector<Points> frames = Frames(64, 3000);
  std::size_t f = 0;
  for (auto _ : state) {
    const Points& frame = frames[f++ % frames.size()];
    benchmark::DoNotOptimize(map.Insert(frame.data(), static_cast<int>(frame.size())));
  }
  SetMapCounters(state, map);
}
BENCHMARK(BM_InsertFrame)->Unit(benchmark::kMicrosecond);

void BM_InsertFrameEmpty(benchmark::State& state) {
  VoxelMap map;
  const std::vector<Points> frames = Frames(16, 3000);
  std::size_t f = 0, added = 0;
  for (auto _ : state) {
    state.PauseTiming();
    map.Clear();
    state.ResumeTiming();
    const Points& frame = frames[f++ % frames.size()];
    added += map.Insert(frame.data(), static_cast<int>(frame.size()));
  }
  state.counters["added"] = static_cast<double>(added) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_InsertFrameEmpty)->Unit(benchmark::kMicrosecond);

void BM_RemoveOutside(benchmark::State& state) {
  VoxelMap map = GarageMap(1.0);
  for (auto _ : state) benchmark::DoNotOptimize(map.RemoveOutside(Eigen::Vector3d(19.6, 16.9, 1.0), 40.0));
  SetMapCounters(state, map);
}
BENCHMARK(BM_RemoveOutside)->Unit(benchmark::kMicrosecond);

void BM_FitPlane(benchmark::State& state) {
  const VoxelMap map = GarageMap(1.0);
  const Points queries = Queries(4096, 0.05, 4);
  std::vector<std::vector<MapNeighbor>> sets;
  for (const Eigen::Vector3f& q : queries) {
    std::vector<MapNeighbor> nn(5);
    if (map.Nearest(q, 5, 1.0f, nn.data()) == 5) sets.push_back(nn);
  }
  std::size_t i = 0, planes = 0;
  Plane plane{};
  for (auto _ : state) {
    planes += FitPlane(sets[i++ % sets.size()].data(), 5, 0.1f, &plane);
    benchmark::DoNotOptimize(plane);
  }
  state.counters["valid"] = static_cast<double>(planes) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_FitPlane)->Unit(benchmark::kNanosecond);

void BM_FrameIteration(benchmark::State& state) {
  const VoxelMap map = GarageMap(1.0);
  const Points frame = Queries(3000, 0.05, 5);
  MapNeighbor out[5];
  Plane plane{};
  for (auto _ : state) {
    int valid = 0;
    for (const Eigen::Vector3f& q : frame) {
      if (map.Nearest(q, 5, 1.0f, out) == 5) valid += FitPlane(out, 5, 0.1f, &plane);
    }
    benchmark::DoNotOptimize(valid);
  }
}
BENCHMARK(BM_FrameIteration)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace spinner::systems::estimators

BENCHMARK_MAIN();
