// bench_occupancy_map: OccupancyMap (systems/mapping/occupancy_map.h) at the onboard
// map's sizes: 0.2 m voxels, the default 40 x 40 x 10 m window (200 x 200 x 50).
//
// The scene: a garage-like hall, 40 x 30 m, 4 m high, 0.6 m square pillars every 8 m,
// the sensor 1.5 m above the floor near the middle. A frame is 20,000 returns of a
// spinning, tilted Mid-360-like pattern: per point, the sensor's own rosette (azimuth by
// the golden angle, elevation -7 to 52 deg), the sensor tilted 30 deg about the vehicle's
// x axis, the vehicle's yaw advancing 9.3 rad/s over the 0.1 s frame; returns cast
// analytically against the hall's planes and pillars (ranges ~1-25 m).
//   BM_InsertFrame          one frame into the steady-state map (frames of 8 spin phases
//                           and positions in turn); counters: rays traced and voxels
//                           crossed per frame (discretized endpoints), mean range
//   BM_InsertFrameMoving    Recenter + InsertFrame, flying 0.15 m per frame (1.5 m/s)
//   BM_RecenterOneVoxel     Recenter by one voxel in x (a slab of 200 x 50 leaves and enters)
//   BM_IsOccupiedInflated   per query, uniform in the hall
//   BM_Distance/max_cm      DistanceToNearestOccupied per query, uniform in the hall
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <set>
#include <tuple>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/mapping/occupancy_map.h"

namespace spinner::systems::mapping {
namespace {

using Points = std::vector<Eigen::Vector3f>;

constexpr int kPointsPerFrame = 20000;
const Eigen::Vector3d kHallLo(-20.0, -15.0, -1.5), kHallHi(20.0, 15.0, 2.5);

// The first hit of o + t dir with an axis-aligned box from outside (slab test), or inf.
double HitBoxFromOutside(const Eigen::Vector3d& o, const Eigen::Vector3d& dir, const Eigen::Vector3d& lo,
                         const Eigen::Vector3d& hi) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (dir[i] == 0) {
      if (o[i] < lo[i] || o[i] > hi[i]) return t1;
      continue;
    }
    double a = (lo[i] - o[i]) / dir[i], b = (hi[i] - o[i]) / dir[i];
    if (a > b) std::swap(a, b);
    t0 = std::max(t0, a);
    t1 = std::min(t1, b);
  }
  return t0 <= t1 ? t0 : std::numeric_limits<double>::infinity();
}

double CastHall(const Eigen::Vector3d& o, const Eigen::Vector3d& dir) {
  double t = std::numeric_limits<double>::infinity();
  for (int i = 0; i < 3; ++i) {
    if (dir[i] > 0) t = std::min(t, (kHallHi[i] - o[i]) / dir[i]);
    if (dir[i] < 0) t = std::min(t, (kHallLo[i] - o[i]) / dir[i]);
  }
  for (double x = -16.0; x <= 16.0; x += 8.0)
    for (double y = -8.0; y <= 8.0; y += 8.0) {
      const Eigen::Vector3d c(x + 4.0, y + 4.0, 0.0);
      t = std::min(t, HitBoxFromOutside(o, dir, c + Eigen::Vector3d(-0.3, -0.3, kHallLo.z()),
                                        c + Eigen::Vector3d(0.3, 0.3, kHallHi.z())));
    }
  return t;
}

// One frame from position o at spin phase yaw0.
Points Frame(const Eigen::Vector3d& o, double yaw0, double* mean_range) {
  constexpr double kGolden = 2.39996322972865332, kOmega = 9.3, kPeriod = 0.1;
  const double sin_lo = std::sin(-7.0 * M_PI / 180.0), sin_hi = std::sin(52.0 * M_PI / 180.0);
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(30.0 * M_PI / 180.0, Eigen::Vector3d::UnitX()).toRotationMatrix();
  Points out;
  out.reserve(kPointsPerFrame);
  double sum = 0;
  for (int j = 0; j < kPointsPerFrame; ++j) {
    const double az = kGolden * j;
    const double s = sin_lo + (sin_hi - sin_lo) * std::fmod(0.618033988749895 * j * 7.0, 1.0);
    const double c = std::sqrt(1.0 - s * s);
    const Eigen::Vector3d dir_S(c * std::cos(az), c * std::sin(az), s);
    const double yaw = yaw0 + kOmega * kPeriod * j / kPointsPerFrame;
    const Eigen::Vector3d dir_W = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) * (tilt * dir_S);
    const double t = CastHall(o, dir_W);
    sum += t;
    out.push_back((o + t * dir_W).cast<float>());
  }
  *mean_range = sum / kPointsPerFrame;
  return out;
}

struct Frames {
  std::vector<Eigen::Vector3d> origins;
  std::vector<Points> points;
  double mean_range = 0;
};

const Frames& StaticFrames() {
  static const Frames frames = [] {
    Frames f;
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d o(0.3 * std::cos(k), 0.3 * std::sin(k), 0.05 * k);
      double range = 0;
      f.origins.push_back(o);
      f.points.push_back(Frame(o, 0.93 * k, &range));
      f.mean_range += range / 8;
    }
    return f;
  }();
  return frames;
}

// Rays traced and voxels crossed in a frame (for the counters), by the default
// discretized insertion: one ray per distinct endpoint voxel, to its centre.
void CountTraversal(const Frames& f, double* rays, double* voxels) {
  std::set<std::tuple<int, int, int>> ends;
  *rays = *voxels = 0;
  for (const Eigen::Vector3f& p : f.points[0]) {
    const VoxelKey k = KeyOf(p.cast<double>(), 0.2);
    if (!ends.emplace(k.x, k.y, k.z).second) continue;
    const Eigen::Vector3d centre((k.x + 0.5) * 0.2, (k.y + 0.5) * 0.2, (k.z + 0.5) * 0.2);
    SegmentTraversal walk(f.origins[0], centre, 0.2);
    walk.ForEach([&](int, int, int) {
      ++*voxels;
      return true;
    });
    ++*rays;
  }
}

void BM_InsertFrame(benchmark::State& state) {
  const Frames& f = StaticFrames();
  OccupancyMap map;
  for (int k = 0; k < 8; ++k) map.InsertFrame(f.origins[k], f.points[k]);
  int k = 0;
  for (auto _ : state) {
    map.InsertFrame(f.origins[k], f.points[k]);
    k = (k + 1) % 8;
  }
  double rays = 0, voxels = 0;
  CountTraversal(f, &rays, &voxels);
  state.counters["points"] = kPointsPerFrame;
  state.counters["rays"] = rays;
  state.counters["voxels_crossed"] = voxels;
  state.counters["mean_range_m"] = f.mean_range;
  state.counters["occupied"] = static_cast<double>(map.OccupiedVoxels().size());
}
BENCHMARK(BM_InsertFrame)->Unit(benchmark::kMillisecond)->Repetitions(9)->ReportAggregatesOnly(true);

void BM_InsertFrameMoving(benchmark::State& state) {
  const Frames& f = StaticFrames();
  OccupancyMap map;
  int k = 0;
  double x = -6.0;
  for (auto _ : state) {
    const Eigen::Vector3d o = f.origins[k] + Eigen::Vector3d(x, 0.0, 0.0);
    map.Recenter(o);
    state.PauseTiming();
    Points moved = f.points[k];
    for (Eigen::Vector3f& p : moved) p.x() += static_cast<float>(x);  // the hall moves along, as in a long hall
    state.ResumeTiming();
    map.InsertFrame(o, moved);
    k = (k + 1) % 8;
    x += 0.15;
    if (x > 6.0) x = -6.0;
  }
}
BENCHMARK(BM_InsertFrameMoving)->Unit(benchmark::kMillisecond)->Repetitions(5)->ReportAggregatesOnly(true);

void BM_RecenterOneVoxel(benchmark::State& state) {
  const Frames& f = StaticFrames();
  OccupancyMap map;
  for (int k = 0; k < 8; ++k) map.InsertFrame(f.origins[k], f.points[k]);
  double x = 0.1;
  for (auto _ : state) {
    x += 0.2;
    map.Recenter(Eigen::Vector3d(x, 0.1, 0.1));
  }
}
BENCHMARK(BM_RecenterOneVoxel)->Unit(benchmark::kMicrosecond);

std::vector<Eigen::Vector3d> Queries() {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> ux(-19.5, 19.5), uy(-14.5, 14.5), uz(-1.4, 2.4);
  std::vector<Eigen::Vector3d> q;
  for (int i = 0; i < 4096; ++i) q.emplace_back(ux(rng), uy(rng), uz(rng));
  return q;
}

void BM_IsOccupiedInflated(benchmark::State& state) {
  const Frames& f = StaticFrames();
  OccupancyMap map;
  for (int k = 0; k < 8; ++k) map.InsertFrame(f.origins[k], f.points[k]);
  const std::vector<Eigen::Vector3d> q = Queries();
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(map.IsOccupiedInflated(q[i]));
    i = (i + 1) & 4095;
  }
}
BENCHMARK(BM_IsOccupiedInflated);

void BM_Distance(benchmark::State& state) {
  const Frames& f = StaticFrames();
  OccupancyMap map;
  for (int k = 0; k < 8; ++k) map.InsertFrame(f.origins[k], f.points[k]);
  const std::vector<Eigen::Vector3d> q = Queries();
  const double max_d = state.range(0) / 100.0;
  std::size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(map.DistanceToNearestOccupied(q[i], max_d));
    i = (i + 1) & 4095;
  }
}
BENCHMARK(BM_Distance)->Arg(50)->Arg(100)->Arg(200)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace spinner::systems::mapping

BENCHMARK_MAIN();
