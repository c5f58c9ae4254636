// VoxelMap against brute force: the k-NN search (every k, radius, and query
// kind), the one-point-per-leaf downsampling, RemoveOutside, and the memory of
// a 5-minute flight with a sliding 30 m map, which must stay under a bound
// derived from the scene's surface within the radius.
#include "spinner/systems/estimators/voxel_map.h"

#include <malloc.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::estimators {
namespace {

using Points = std::vector<Eigen::Vector3f>;

float D2(const Eigen::Vector3f& p, const Eigen::Vector3f& q) {  // the formula voxel_map.h documents
  const float dx = p.x() - q.x(), dy = p.y() - q.y(), dz = p.z() - q.z();
  return dx * dx + dy * dy + dz * dz;
}

bool Lex(const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
  return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
}

Points Sorted(Points p) {
  std::sort(p.begin(), p.end(), Lex);
  return p;
}

Points MapPoints(const VoxelMap& map) {
  Points p;
  map.CopyPoints(&p);
  return Sorted(p);
}

std::tuple<std::int64_t, std::int64_t, std::int64_t> Leaf(const Eigen::Vector3f& p, double leaf) {
  return {static_cast<std::int64_t>(std::floor(p.x() / leaf)), static_cast<std::int64_t>(std::floor(p.y() / leaf)),
          static_cast<std::int64_t>(std::floor(p.z() / leaf))};
}

/// A garage-like test cloud around the origin (negative coordinates too): two
/// planes, a tilted plane, a pillar and scattered points.
Points TestCloud(int n, std::mt19937* rng) {
  std::uniform_real_distribution<float> u(-6.0f, 6.0f), h(0.0f, 2.6f), e(-0.02f, 0.02f), s(0.0f, 1.0f);
  Points cloud;
  for (int i = 0; i < n; ++i) {
    const float x = u(*rng), y = u(*rng);
    switch (i % 5) {
      case 0: cloud.emplace_back(x, y, e(*rng)); break;                                    // floor
      case 1: cloud.emplace_back(x, -3.0f + e(*rng), h(*rng)); break;                      // wall
      case 2: cloud.emplace_back(x, y, 0.3f * x - 0.2f * y + 1.0f); break;                 // tilted
      case 3: cloud.emplace_back(1.0f + 0.3f * s(*rng), -1.0f + e(*rng), h(*rng)); break;  // pillar face
      default: cloud.emplace_back(x, y, 3.0f * s(*rng) - 0.5f); break;                     // clutter
    }
  }
  return cloud;
}

/// The k nearest of `points` within r, by the documented order (d2, x, y, z).
std::vector<MapNeighbor> BruteNearest(const Points& points, const Eigen::Vector3f& q, int k, float r) {
  std::vector<MapNeighbor> all;
  for (const Eigen::Vector3f& p : points) {
    const float d2 = D2(p, q);
    if (d2 <= r * r) all.push_back({p, d2});
  }
  std::sort(all.begin(), all.end(), [](const MapNeighbor& a, const MapNeighbor& b) {
    return a.squared_distance_m2 != b.squared_distance_m2 ? a.squared_distance_m2 < b.squared_distance_m2
                                                          : Lex(a.point, b.point);
  });
  if (static_cast<int>(all.size()) > k) all.resize(k);
  return all;
}

/// Nearest equals brute force for every query, k and radius; returns the number of results seen.
int ExpectNearestIsExact(const VoxelMap& map, const Points& queries, const std::vector<float>& radii) {
  const Points points = MapPoints(map);
  int results = 0;
  MapNeighbor out[8];
  for (const Eigen::Vector3f& q : queries) {
    for (int k : {1, 5, 8}) {
      for (float r : radii) {
        const std::vector<MapNeighbor> truth = BruteNearest(points, q, k, r);
        const int count = map.Nearest(q, k, r, out);
        EXPECT_EQ(count, static_cast<int>(truth.size())) << "q " << q.transpose() << " k " << k << " r " << r;
        for (int i = 0; i < std::min(count, static_cast<int>(truth.size())); ++i) {
          EXPECT_EQ(out[i].point, truth[i].point) << "q " << q.transpose() << " k " << k << " r " << r << " i " << i;
          EXPECT_FLOAT_EQ(out[i].squared_distance_m2, truth[i].squared_distance_m2);
        }
        results += count;
      }
    }
  }
  return results;
}

TEST(VoxelMapTest, NearestEqualsBruteForce) {
  for (const double voxel : {0.2, 0.4, 1.0, 2.0}) {
    SCOPED_TRACE(voxel);
    std::mt19937 rng(11);
    VoxelMap map({0.2, voxel, 2'000'000});
    const Points cloud = TestCloud(20000, &rng);
    map.Insert(cloud.data(), static_cast<int>(cloud.size()));
    Points queries;
    std::uniform_real_distribution<float> u(-7.0f, 7.0f), z(-1.0f, 3.5f), j(-0.05f, 0.05f);
    for (int i = 0; i < 150; ++i) queries.emplace_back(u(rng), u(rng), z(rng));  // in and around the map
    for (int i = 0; i < 150; ++i) {                                              // near map points (the LIO case)
      const Eigen::Vector3f& p = cloud[rng() % cloud.size()];
      queries.emplace_back(p.x() + j(rng), p.y() + j(rng), p.z() + j(rng));
    }
    for (int i = -4; i <= 4; ++i) {  // on voxel and leaf boundaries, negative too
      queries.emplace_back(static_cast<float>(i), -1.0f, 0.0f);
      queries.emplace_back(0.2f * static_cast<float>(i), static_cast<float>(-i), 2.0f);
      queries.emplace_back(static_cast<float>(voxel * i), static_cast<float>(voxel * -i), static_cast<float>(voxel));
    }
    queries.push_back(cloud[0]);  // exactly on a map point (distance 0)
    const int results = ExpectNearestIsExact(map, queries, {0.0f, 0.05f, 0.3f, 1.0f, 2.5f});
    EXPECT_GT(results, 10000);

    MapNeighbor out[8];  // far outside the map: nothing
    for (const Eigen::Vector3f& q : {Eigen::Vector3f(100, 0, 0), Eigen::Vector3f(-1e6f, 3, 2),
                                     Eigen::Vector3f(0, 0, 1e30f), Eigen::Vector3f(-3e38f, 0, 0)}) {
      EXPECT_EQ(map.Nearest(q, 8, 1.0f, out), 0) << q.transpose();
    }
  }
}

TEST(VoxelMapTest, NearestOrdersTiesByCoordinatesAndSearchesBallsWiderThanTheMap) {
  // Leaf centres of a lattice; queries on lattice corners have 8 equidistant neighbours.
  VoxelMap map;
  Points lattice;
  for (int i = -6; i < 6; ++i)
    for (int j = -6; j < 6; ++j)
      for (int k = -6; k < 6; ++k) lattice.emplace_back(0.2f * i + 0.1f, 0.2f * j + 0.1f, 0.2f * k + 0.1f);
  ASSERT_EQ(map.Insert(lattice.data(), static_cast<int>(lattice.size())), static_cast<int>(lattice.size()));
  Points queries;
  for (int i = -5; i <= 5; ++i) queries.emplace_back(0.2f * i, 0.2f * i, -0.2f * i);
  ExpectNearestIsExact(map, queries, {0.2f, 0.35f, 1.0f});
  // A radius spanning more voxels than the map holds: the scan-all path.
  // (1e30 squared overflows float: the bound is clamped, still exact.)
  ExpectNearestIsExact(map, {Eigen::Vector3f(30, 0, 0), Eigen::Vector3f(0.1f, 0.1f, 0.1f)},
                       {50.0f, 1e6f, 3e18f, 1e30f});
}

TEST(VoxelMapTest, KeepsTheFirstPointOfEachLeafAndCountsRejections) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<float> u(-1.0f, 1.0f);
  Points dense;
  for (int i = 0; i < 50000; ++i) dense.emplace_back(u(rng), u(rng), 0.5f * u(rng));
  VoxelMap map;
  const int added = map.Insert(dense.data(), static_cast<int>(dense.size()));

  std::set<std::tuple<std::int64_t, std::int64_t, std::int64_t>> seen;
  Points first;  // the first point of every leaf, in input order
  for (const Eigen::Vector3f& p : dense) {
    if (seen.insert(Leaf(p, 0.2)).second) first.push_back(p);
  }
  EXPECT_EQ(added, static_cast<int>(first.size()));
  EXPECT_EQ(map.size(), first.size());
  EXPECT_EQ(MapPoints(map), Sorted(first));
  EXPECT_EQ(first.size(), 10u * 10u * 6u);  // [-1, 1)^2 x [-0.5, 0.5): leaves -5..4 in x, y and -3..2 in z

  VoxelMapStats s = map.stats();
  EXPECT_EQ(s.points, map.size());
  EXPECT_EQ(s.voxels, 2u * 2u * 2u);
  EXPECT_EQ(s.bytes, map.memory_bytes());
  EXPECT_EQ(s.inserted, added);
  EXPECT_EQ(s.rejected_duplicate, 50000 - added);
  EXPECT_EQ(s.rejected_full + s.removed, 0);

  EXPECT_EQ(map.Insert(dense.data(), static_cast<int>(dense.size())), 0);  // again: nothing new
  s = map.stats();
  EXPECT_EQ(s.inserted, added);
  EXPECT_EQ(s.rejected_duplicate, 100000 - added);
  EXPECT_EQ(MapPoints(map), Sorted(first));
}

TEST(VoxelMapTest, MaxPointsCapsTheMap) {
  VoxelMap map({0.2, 1.0, 100});
  Points line;
  for (int i = 0; i < 1000; ++i) line.emplace_back(0.2f * i + 0.1f, 0.1f, 0.1f);
  EXPECT_EQ(map.Insert(line.data(), 1000), 100);
  EXPECT_EQ(map.size(), 100u);
  EXPECT_EQ(map.stats().rejected_full, 900);
  EXPECT_EQ(map.Insert(line.data(), 10), 0);  // duplicates, not "full"
  EXPECT_EQ(map.stats().rejected_duplicate, 10);
}

TEST(VoxelMapTest, RemoveOutsideRemovesExactlyThePointsOutsideAndFreesMemory) {
  std::mt19937 rng(5);
  VoxelMap map;
  Points cloud = TestCloud(40000, &rng);
  map.Insert(cloud.data(), static_cast<int>(cloud.size()));
  std::uniform_real_distribution<float> u(-5.0f, 5.0f);
  std::size_t bytes = map.memory_bytes();
  for (const double radius : {7.0, 5.0, 3.3, 2.0, 0.75}) {
    const Eigen::Vector3d c(0.37 * radius - 1.0, -0.5, 1.1);
    Points kept;
    for (const Eigen::Vector3f& p : MapPoints(map)) {
      if ((p.cast<double>() - c).squaredNorm() <= radius * radius) kept.push_back(p);
    }
    const std::size_t before = map.size();
    EXPECT_EQ(map.RemoveOutside(c, radius), before - kept.size()) << radius;
    EXPECT_EQ(MapPoints(map), kept) << radius;
    EXPECT_LT(map.memory_bytes(), bytes) << radius;
    bytes = map.memory_bytes();
    // The table still finds every voxel after the erasures.
    Points queries;
    for (int i = 0; i < 60; ++i) queries.emplace_back(u(rng), u(rng), u(rng) * 0.3f + 1.0f);
    ExpectNearestIsExact(map, queries, {0.3f, 1.0f});
  }
  EXPECT_EQ(map.stats().removed, static_cast<std::int64_t>(map.stats().inserted - map.size()));
  // Refill after the removals: the erased voxels come back.
  map.Insert(cloud.data(), static_cast<int>(cloud.size()));
  Points queries(cloud.begin(), cloud.begin() + 100);
  ExpectNearestIsExact(map, queries, {1.0f});
  // A ball far away: everything goes, and the table and the voxel list shrink back.
  const std::size_t all = map.size();
  EXPECT_EQ(map.RemoveOutside(Eigen::Vector3d(1e3, 0, 0), 1.0), all);
  EXPECT_EQ(map.size(), 0u);
  EXPECT_EQ(map.stats().voxels, 0u);
  EXPECT_LT(map.memory_bytes(), 2000u);
}

/// The garage of the flight test: a corridor along x, floor z = 0.1, ceiling
/// z = 2.7, walls y = +/-10.1, 0.5 m square pillars every 8 m at y = +/-4. Every
/// surface (with its +/-3 cm noise) lies inside one layer of 0.2 m leaves.
struct Corridor {
  static constexpr double kFloor = 0.1, kCeiling = 2.7, kWall = 10.1, kPillarY = 4.0, kPillarHalf = 0.25;
  static constexpr double kPillarPitch = 8.0;

  /// A frame: random surface points within range_m of the sensor at c.
  static Points Frame(const Eigen::Vector3d& c, double range_m, int n, std::mt19937* rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0), e(-0.03, 0.03);
    Points frame;
    while (static_cast<int>(frame.size()) < n) {
      const double x = c.x() + range_m * (2.0 * u(*rng) - 1.0), pick = u(*rng);
      Eigen::Vector3d p;
      if (pick < 0.6) {
        p = {x, kWall * (2.0 * u(*rng) - 1.0), (pick < 0.3 ? kFloor : kCeiling) + e(*rng)};
      } else if (pick < 0.8) {
        p = {x, (pick < 0.7 ? kWall : -kWall) + e(*rng), kFloor + (kCeiling - kFloor) * u(*rng)};
      } else {  // a face of the pillar nearest x
        const double px = kPillarPitch * std::round((x - 4.0) / kPillarPitch) + 4.0;
        const double py = u(*rng) < 0.5 ? kPillarY : -kPillarY;
        const double along = kPillarHalf * (2.0 * u(*rng) - 1.0), side = u(*rng) < 0.5 ? -kPillarHalf : kPillarHalf;
        const double z = kFloor + (kCeiling - kFloor) * u(*rng);
        p = u(*rng) < 0.5 ? Eigen::Vector3d(px + side + e(*rng), py + along, z)
                          : Eigen::Vector3d(px + along, py + side + e(*rng), z);
      }
      if ((p - c).norm() <= range_m) frame.push_back(p.cast<float>());
    }
    return frame;
  }

  /// An upper bound on the leaves (0.2 m) holding points within radius_m of c:
  /// floor and ceiling: one leaf layer over x in [c - r, c + r] (2r/s + 2
  /// columns) times 102 rows (y in +/-10.1); walls: 2r/s + 2 columns times 14
  /// layers (z in [0.07, 2.73]); pillars within r + 0.25 in x: 4 faces of 4 x 14
  /// leaves each. The disk of the floor within the ball (r = 30, 1.3 m below)
  /// fills ~95 % of its strip, so the bound is tight.
  static double LeafBound(double radius_m) {
    const double s = 0.2, columns = std::floor(2.0 * radius_m / s) + 2.0;
    const double pillars = 2.0 * (std::floor((2.0 * radius_m + 0.5) / kPillarPitch) + 1.0);
    return 2.0 * columns * 102.0 + 2.0 * columns * 14.0 + pillars * 4.0 * 4.0 * 14.0;
  }
};

TEST(VoxelMapTest, MemoryStaysBoundedOverAFiveMinuteFlight) {
  // 300 s at 10 Hz along 300 m of corridor, 2500 points per frame out to 40 m,
  // RemoveOutside(sensor, 30 m) after every frame.
  std::mt19937 rng(9);
  VoxelMap map;
  const double radius = 30.0, bound = Corridor::LeafBound(radius);
  std::size_t max_size = 0, max_bytes = 0, max_bytes_first_minute = 0;
  for (int frame = 0; frame < 3000; ++frame) {
    const double t = 0.1 * frame;
    const Eigen::Vector3d sensor(1.0 * t, 3.0 * std::sin(0.2 * t), 1.4);
    const Points points = Corridor::Frame(sensor, 40.0, 2500, &rng);
    map.Insert(points.data(), static_cast<int>(points.size()));
    map.RemoveOutside(sensor, radius);
    max_size = std::max(max_size, map.size());
    max_bytes = std::max(max_bytes, map.memory_bytes());
    if (t < 60.0) max_bytes_first_minute = max_bytes;
  }
  const VoxelMapStats s = map.stats();
  const double bytes_per_point = static_cast<double>(s.bytes) / static_cast<double>(s.points);
  std::printf("flight: %zu points (bound %.0f, max %zu), %zu voxels, %zu B now (max %zu, first minute %zu), "
              "%.1f B/point; inserted %lld, removed %lld, duplicates %lld\n",
              s.points, bound, max_size, s.voxels, s.bytes, max_bytes, max_bytes_first_minute, bytes_per_point,
              static_cast<long long>(s.inserted), static_cast<long long>(s.removed),
              static_cast<long long>(s.rejected_duplicate));
  EXPECT_LE(static_cast<double>(max_size), bound);
  EXPECT_GT(static_cast<double>(s.points), 0.8 * bound);          // the map is dense: the bound is not slack
  EXPECT_GT(s.inserted, static_cast<std::int64_t>(4.0 * bound));  // without removal it would have grown 4x
  EXPECT_EQ(s.removed, s.inserted - static_cast<std::int64_t>(s.points));
  // Memory follows the points: at most 48 B per bounded point (the layout's
  // 16 B entry, arrays at most ~2x full, and the voxel and table overhead),
  // and no growth after the first minute.
  EXPECT_LE(static_cast<double>(max_bytes), 48.0 * bound);
  EXPECT_LE(max_bytes, max_bytes_first_minute + max_bytes_first_minute / 20);
}

TEST(VoxelMapTest, MemoryBytesIsHonest) {
  const auto heap = [] {
    const struct mallinfo2 m = mallinfo2();
    return static_cast<double>(m.uordblks + m.hblkhd);
  };
  std::mt19937 rng(2);
  const Points cloud = Corridor::Frame(Eigen::Vector3d(0, 0, 1.4), 40.0, 400000, &rng);
  const double before = heap();
  {
    VoxelMap map;
    map.Insert(cloud.data(), static_cast<int>(cloud.size()));
    const double held = heap() - before, estimate = static_cast<double>(map.memory_bytes());
    std::printf("memory: %zu points, estimate %.0f B, malloc says %.0f B\n", map.size(), estimate, held);
    EXPECT_NEAR(estimate, held, 0.1 * held);
    map.RemoveOutside(Eigen::Vector3d(0, 0, 1.4), 10.0);
    const double held_after = heap() - before, estimate_after = static_cast<double>(map.memory_bytes());
    EXPECT_NEAR(estimate_after, held_after, 0.15 * held_after);
  }
}

TEST(VoxelMapTest, NonFinitePointsThrowNamingTheIndexAndAddNothing) {
  VoxelMap map;
  Points cloud = {{0.1f, 0.1f, 0.1f}, {1.5f, 0.1f, 0.1f}};
  map.Insert(cloud.data(), 2);
  const Points before = MapPoints(map);
  Points bad = {{3.1f, 0.1f, 0.1f}, {4.1f, 0.1f, 0.1f}, {2.0f, std::nanf(""), 0.0f}, {5.0f, 0.0f, 0.0f}};
  EXPECT_MESSAGE(map.Insert(bad.data(), 4), "point 2 of 4", "not finite", "nothing was added");
  bad[2] = {0.0f, 0.0f, INFINITY};
  EXPECT_MESSAGE(map.Insert(bad.data(), 4), "point 2 of 4", "not finite");
  bad[2] = {0.0f, -1e30f, 0.0f};
  EXPECT_MESSAGE(map.Insert(bad.data(), 4), "point 2 of 4", "outside the map's range");
  EXPECT_EQ(MapPoints(map), before);
  EXPECT_EQ(map.stats().inserted, 2);
  EXPECT_EQ(map.stats().rejected_duplicate, 0);
  MapNeighbor out[2];
  EXPECT_MESSAGE(map.Nearest(Eigen::Vector3f(NAN, 0, 0), 2, 1.0f, out), "finite query");
  EXPECT_MESSAGE(map.Nearest(Eigen::Vector3f::Zero(), -1, 1.0f, out), "k >= 0 (got -1)");
  EXPECT_MESSAGE(map.Nearest(Eigen::Vector3f::Zero(), 2, -1.0f, out), "max_distance_m >= 0 (got -1)");
  EXPECT_MESSAGE(map.RemoveOutside(Eigen::Vector3d::Zero(), NAN), "radius_m >= 0");
}

TEST(VoxelMapTest, BadParamsThrowNamingTheParam) {
  EXPECT_MESSAGE(VoxelMap({0.0, 1.0, 10}), "leaf_size_m", "positive");
  EXPECT_MESSAGE(VoxelMap({NAN, 1.0, 10}), "leaf_size_m", "finite");
  EXPECT_MESSAGE(VoxelMap({0.2, -1.0, 10}), "voxel_size_m", "positive");
  EXPECT_MESSAGE(VoxelMap({0.2, INFINITY, 10}), "voxel_size_m", "finite");
  EXPECT_MESSAGE(VoxelMap({0.2, 0.5, 10}), "voxel_size_m (0.5)", "whole multiple", "leaf_size_m (0.2)");
  EXPECT_MESSAGE(VoxelMap({0.2, 0.1, 10}), "voxel_size_m", "whole multiple");
  EXPECT_MESSAGE(VoxelMap({0.2, 1.0, 0}), "max_points", ">= 1");
  EXPECT_NO_THROW(VoxelMap({0.1, 0.3, 1}));
}

TEST(VoxelMapTest, NearestAllocatesNothing) {
  std::mt19937 rng(4);
  VoxelMap map;
  const Points cloud = TestCloud(20000, &rng);
  map.Insert(cloud.data(), static_cast<int>(cloud.size()));
  MapNeighbor out[8];
  int found = 0;
  {
    spinner::testing::CountAllocations count;
    for (const Eigen::Vector3f& q : cloud) found += map.Nearest(q + Eigen::Vector3f(0.03f, 0, 0), 5, 1.0f, out);
    found += map.Nearest(Eigen::Vector3f::Zero(), 8, 1e6f, out);  // the scan-all path
    EXPECT_EQ(count.count(), 0);
  }
  EXPECT_GT(found, 5 * 19000);
}

TEST(VoxelMapTest, ConcurrentNearestCallsAgree) {
  std::mt19937 rng(10);
  VoxelMap map;
  const Points cloud = TestCloud(20000, &rng);
  map.Insert(cloud.data(), static_cast<int>(cloud.size()));
  std::vector<MapNeighbor> truth(5 * 2000);
  for (int i = 0; i < 2000; ++i) map.Nearest(cloud[i], 5, 1.0f, &truth[5 * i]);
  std::vector<int> mismatches(4, 0);
  std::vector<std::thread> threads;
  for (int t = 0; t < 4; ++t) {
    threads.emplace_back([&, t] {
      MapNeighbor out[5];
      for (int rep = 0; rep < 5; ++rep) {
        for (int i = 0; i < 2000; ++i) {
          const int n = map.Nearest(cloud[i], 5, 1.0f, out);
          for (int j = 0; j < n; ++j) mismatches[t] += out[j].point != truth[5 * i + j].point;
        }
      }
    });
  }
  for (std::thread& t : threads) t.join();
  EXPECT_EQ(mismatches, std::vector<int>(4, 0));
}

TEST(VoxelMapTest, WritePlyRoundTrips) {
  std::mt19937 rng(6);
  VoxelMap map;
  const Points cloud = TestCloud(3000, &rng);
  map.Insert(cloud.data(), static_cast<int>(cloud.size()));
  const std::string path = ::testing::TempDir() + "voxel_map_test.ply";
  map.WritePly(path);
  std::ifstream in(path, std::ios::binary);
  std::string line, header;
  while (std::getline(in, line) && line != "end_header") header += line + "\n";
  EXPECT_EQ(header, "ply\nformat binary_little_endian 1.0\ncomment spinner VoxelMap\nelement vertex " +
                        std::to_string(map.size()) + "\nproperty float x\nproperty float y\nproperty float z\n");
  Points read(map.size());
  for (Eigen::Vector3f& p : read) {
    unsigned char b[12];
    in.read(reinterpret_cast<char*>(b), 12);
    for (int i = 0; i < 3; ++i) {
      const std::uint32_t u = b[4 * i] | b[4 * i + 1] << 8 | b[4 * i + 2] << 16 | std::uint32_t{b[4 * i + 3]} << 24;
      std::memcpy(&p[i], &u, 4);
    }
  }
  ASSERT_TRUE(in.good());
  EXPECT_EQ(in.peek(), std::ifstream::traits_type::eof());
  EXPECT_EQ(Sorted(read), MapPoints(map));
  std::remove(path.c_str());
  EXPECT_MESSAGE(map.WritePly("/nonexistent-dir/map.ply"), "/nonexistent-dir/map.ply");
}

TEST(VoxelMapTest, ClearEmptiesReleasesAndResets) {
  std::mt19937 rng(8);
  VoxelMap map;
  const Points cloud = TestCloud(5000, &rng);
  map.Insert(cloud.data(), static_cast<int>(cloud.size()));
  map.Clear();
  const VoxelMapStats s = map.stats();
  EXPECT_EQ(s.points + s.voxels + s.bytes, 0u);
  EXPECT_EQ(s.inserted + s.rejected_duplicate + s.rejected_full + s.removed, 0);
  MapNeighbor out[1];
  EXPECT_EQ(map.Nearest(cloud[0], 1, 1.0f, out), 0);
  const int added = map.Insert(cloud.data(), static_cast<int>(cloud.size()));
  EXPECT_EQ(static_cast<std::size_t>(added), MapPoints(map).size());
  EXPECT_EQ(map.stats().inserted, added);
}

}  // namespace
}  // namespace spinner::systems::estimators
