// OccupancyMap against independent truths: a box room scanned from known poses
// (rays cast analytically against its planes) against a brute-force replay of the
// documented update (voxels met by each ray from the slab test of segment_voxels.h,
// not the DDA), the closed-form log-odds counts, the rolling window's memory and
// forgetting, and inflation and distance against brute force over every occupied voxel.
#include "spinner/systems/mapping/occupancy_map.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <stdexcept>
#include <vector>

#include <gtest/gtest.h>

#include "tests/systems/mapping/segment_voxels.h"
#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::mapping {
namespace {

using testing::BruteForceSegmentVoxels;
using testing::Key;
using State = OccupancyMap::State;
using Points = std::vector<Eigen::Vector3f>;

// An axis-aligned box room [lo, hi]; its walls sit mid-voxel at 0.2 m resolution.
struct Room {
  Eigen::Vector3d lo{-2.1, -1.7, -0.1};
  Eigen::Vector3d hi{2.3, 1.9, 2.1};
  // The first wall a ray from inside hits.
  Eigen::Vector3d Cast(const Eigen::Vector3d& o, const Eigen::Vector3d& dir) const {
    double t = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 3; ++i) {
      if (dir[i] > 0) t = std::min(t, (hi[i] - o[i]) / dir[i]);
      if (dir[i] < 0) t = std::min(t, (lo[i] - o[i]) / dir[i]);
    }
    return o + t * dir;
  }
};

Points Scan(const Room& room, const Eigen::Vector3d& o, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g;
  Points out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
    out.push_back(room.Cast(o, dir).cast<float>());
  }
  return out;
}

Key K(const VoxelKey& k) { return Key(k.x, k.y, k.z); }
VoxelKey V(const Key& k) { return VoxelKey{std::get<0>(k), std::get<1>(k), std::get<2>(k)}; }

// The documented update, replayed voxel by voxel with the brute-force segment voxels.
class ReferenceMap {
 public:
  explicit ReferenceMap(const OccupancyMapParams& p) : p_(p) {}
  void Insert(const Eigen::Vector3d& o, const Points& points, const OccupancyMap& window) {
    std::set<Key> hits, misses;
    for (const Eigen::Vector3f& pf : points) {
      const Eigen::Vector3d p = pf.cast<double>();
      const Key key = K(KeyOf(p, p_.resolution_m));
      if (p_.discretize_endpoints && window.InWindow(V(key))) {
        // One ray per distinct endpoint voxel, to its centre.
        if (!hits.insert(key).second) continue;
        for (const Key& k : BruteForceSegmentVoxels(o, window.CenterOf(V(key)), p_.resolution_m)) misses.insert(k);
        continue;
      }
      for (const Key& k : BruteForceSegmentVoxels(o, p, p_.resolution_m)) misses.insert(k);
      hits.insert(key);
    }
    for (const Key& k : misses) {
      if (window.InWindow(V(k)) && !hits.count(k)) Add(k, p_.log_odds_miss);
    }
    for (const Key& k : hits) {
      if (window.InWindow(V(k))) Add(k, p_.log_odds_hit);
    }
  }
  State At(const Key& k) const {
    const auto it = L_.find(k);
    const double L = it == L_.end() ? 0.0 : it->second;
    if (L >= p_.occupied_threshold) return State::kOccupied;
    if (L <= p_.free_threshold) return State::kFree;
    return State::kUnknown;
  }
  const std::map<Key, double>& log_odds() const { return L_; }

 private:
  void Add(const Key& k, double delta) {
    double& L = L_[k];
    L = std::min(p_.log_odds_max, std::max(p_.log_odds_min, L + delta));
  }
  OccupancyMapParams p_;
  std::map<Key, double> L_;
};

OccupancyMapParams SmallWindow() {
  OccupancyMapParams p;
  p.window_size_m = {{8.0, 6.0, 4.0}};
  return p;
}

// Generic positions: from a position with few decimals (1.31, 0.93), a ray to a voxel centre
// can pass exactly through a voxel edge, where rounding, not the geometry, decides which side
// the DDA and the slab test take (voxel_traversal.h).
std::vector<Eigen::Vector3d> Poses() {
  return {Eigen::Vector3d(0.0537, 0.0713, 1.0291), Eigen::Vector3d(1.3119, 0.9347, 0.5561),
          Eigen::Vector3d(-1.4423, -0.8071, 1.7037)};
}

class BoxRoom : public ::testing::TestWithParam<bool> {};

TEST_P(BoxRoom, MatchesBruteForceReplay) {
  OccupancyMapParams params = SmallWindow();
  params.discretize_endpoints = GetParam();
  OccupancyMap map(params);
  ReferenceMap reference(params);
  const Room room;
  unsigned seed = 1;
  for (int pass = 0; pass < 2; ++pass) {
    for (const Eigen::Vector3d& o : Poses()) {
      const Points points = Scan(room, o, 400, seed++);
      map.InsertFrame(o, points);
      reference.Insert(o, points, map);
    }
  }
  const double res = params.resolution_m;
  const VoxelKey w = map.window_origin();
  int occupied = 0, free_voxels = 0, unknown_behind = 0;
  for (int x = w.x; x < w.x + map.window_voxels()[0]; ++x)
    for (int y = w.y; y < w.y + map.window_voxels()[1]; ++y)
      for (int z = w.z; z < w.z + map.window_voxels()[2]; ++z) {
        const VoxelKey k{x, y, z};
        const Eigen::Vector3d c = map.CenterOf(k);
        const State s = map.At(c);
        ASSERT_EQ(s, reference.At(K(k))) << "voxel " << x << " " << y << " " << z;
        // Physical truths: occupied voxels hold a wall; free ones overlap the room's inside (a wall
        // voxel a frame's rays crossed but none hit is free after it); behind the walls
        // (farther than the wall voxel) nothing is known.
        const Eigen::Vector3d outside = (room.lo - c).cwiseMax(c - room.hi);
        const Eigen::Vector3d inside = (c - room.lo).cwiseMin(room.hi - c);
        if (s == State::kOccupied) {
          ++occupied;
          EXPECT_LT(std::abs(std::min(inside.minCoeff(), -outside.maxCoeff())), res) << c.transpose();
        }
        if (s == State::kFree) {
          ++free_voxels;
          EXPECT_GT(inside.minCoeff(), -0.5 * res) << c.transpose();
        }
        if (outside.maxCoeff() > res) {
          EXPECT_EQ(s, State::kUnknown) << c.transpose();
          ++unknown_behind;
        }
      }
  EXPECT_GT(occupied, 500);
  EXPECT_GT(free_voxels, 2000);
  EXPECT_GT(unknown_behind, 1000);
  // The log-odds themselves, for every voxel the replay touched.
  for (const auto& [k, L] : reference.log_odds()) {
    EXPECT_NEAR(map.LogOdds(map.CenterOf(V(k))), L, 1e-5);
  }
}

INSTANTIATE_TEST_SUITE_P(OccupancyMap, BoxRoom, ::testing::Values(true, false),
                         [](const ::testing::TestParamInfo<bool>& param_info) { return param_info.param ? "Discretized" : "EveryRay"; });

TEST(OccupancyMap, RepeatedHitsSaturateAtTheClamp) {
  OccupancyMapParams p = SmallWindow();
  OccupancyMap map(p);
  const Eigen::Vector3d o(0.1, 0.1, 0.1), target(1.5, 0.3, 0.5);  // target mid-voxel
  for (int k = 1; k <= 8; ++k) {
    map.InsertFrame(o, {target.cast<float>()});
    EXPECT_NEAR(map.LogOdds(target), std::min(k * p.log_odds_hit, p.log_odds_max), 1e-5) << k;
    EXPECT_EQ(map.At(target), k * p.log_odds_hit >= p.occupied_threshold ? State::kOccupied : State::kUnknown);
  }
  EXPECT_EQ(map.LogOdds(target), static_cast<float>(p.log_odds_max));
  // The origin's voxel and those between were seen free once per frame: saturated at the minimum.
  EXPECT_NEAR(map.LogOdds(o), p.log_odds_min, 1e-6);
  EXPECT_EQ(map.At(Eigen::Vector3d(0.8, 0.2, 0.3)), State::kFree);
  // From the minimum, a hit counts, and so does a miss after it.
  map.InsertFrame(Eigen::Vector3d(-1.1, 0.1, 0.1), {o.cast<float>()});
  EXPECT_NEAR(map.LogOdds(o), p.log_odds_min + p.log_odds_hit, 1e-6);
  map.InsertFrame(o, {target.cast<float>()});
  EXPECT_NEAR(map.LogOdds(o), p.log_odds_min + p.log_odds_hit + p.log_odds_miss, 1e-6);
  // Voxels that were at the minimum, cleared by leaving the window (a slab, then everything)
  // and seen free again, take one miss from unknown.
  const Eigen::Vector3d between = o + 0.4 * (target - o);  // inside a voxel on the ray
  ASSERT_NEAR(map.LogOdds(between), p.log_odds_min, 1e-6);
  for (const double away : {6.0, 50.0}) {
    map.Recenter(Eigen::Vector3d(away, 0.0, 0.0));
    map.Recenter(Eigen::Vector3d::Zero());
    EXPECT_EQ(map.LogOdds(between), 0.0f) << away;
    map.InsertFrame(o, {target.cast<float>()});
    EXPECT_NEAR(map.LogOdds(between), p.log_odds_miss, 1e-6) << away;
    for (int k = 0; k < 6; ++k) map.InsertFrame(o, {target.cast<float>()});
    EXPECT_NEAR(map.LogOdds(between), p.log_odds_min, 1e-6) << away;
  }
}

TEST(OccupancyMap, SaturatedHitThenFreeFlipsAtTheClosedFormCount) {
  OccupancyMapParams p = SmallWindow();
  p.occupied_threshold = 0.75;  // no ties with the miss steps below
  OccupancyMap map(p);
  const Eigen::Vector3d o(0.1, 0.1, 0.1), target(1.5, 0.3, 0.5);
  for (int k = 0; k < 10; ++k) map.InsertFrame(o, {target.cast<float>()});
  ASSERT_FLOAT_EQ(map.LogOdds(target), 3.5f);
  // n misses: L = 3.5 - 0.4 n; occupied until L < 0.75, free from L <= -0.2.
  const double step = -p.log_odds_miss;
  const int n_not_occupied = static_cast<int>(std::floor((p.log_odds_max - p.occupied_threshold) / step)) + 1;
  const int n_free = static_cast<int>(std::ceil((p.log_odds_max - p.free_threshold) / step));
  ASSERT_EQ(n_not_occupied, 7);
  ASSERT_EQ(n_free, 10);
  const Eigen::Vector3d beyond = o + 2.0 * (target - o);  // the ray passes through target's voxel
  for (int n = 1; n <= 12; ++n) {
    map.InsertFrame(o, {beyond.cast<float>(), beyond.cast<float>()});
    const State expected = n < n_not_occupied ? State::kOccupied : (n < n_free ? State::kUnknown : State::kFree);
    EXPECT_EQ(map.At(target), expected) << "after " << n << " frames seen free";
  }
}

TEST(OccupancyMap, OneUpdatePerVoxelPerFrameAndHitsWin) {
  OccupancyMapParams p = SmallWindow();
  OccupancyMap map(p);
  const Eigen::Vector3d o(0.1, 0.1, 0.1), target(1.5, 0.1, 0.1);  // along x, mid-voxel in y and z
  const Eigen::Vector3d beyond = o + 2.0 * (target - o);
  // Three rays through target's voxel, one ending in it: one hit, no miss.
  map.InsertFrame(o, {beyond.cast<float>(), target.cast<float>(), beyond.cast<float>()});
  EXPECT_NEAR(map.LogOdds(target), p.log_odds_hit, 1e-6);
  // Ten rays through one voxel: one miss.
  const Eigen::Vector3d mid = o + 0.5 * (target - o);
  EXPECT_NEAR(map.LogOdds(mid), p.log_odds_miss, 1e-6);
  const std::uint64_t v = map.version();
  map.InsertFrame(o, Points(10, beyond.cast<float>()));
  EXPECT_NEAR(map.LogOdds(mid), 2 * p.log_odds_miss, 1e-6);
  EXPECT_EQ(map.version(), v + 1);
}

TEST(OccupancyMap, LongReturnsInsertFreeSpaceUpToTheMaximumAndNoHit) {
  OccupancyMapParams p;
  p.resolution_m = 0.5;
  p.window_size_m = {{120.0, 4.0, 4.0}};
  p.max_ray_length_m = 40.0;
  OccupancyMap map(p);
  const Eigen::Vector3d o(0.25, 0.25, 0.25);
  map.InsertFrame(o, {Eigen::Vector3f(50.25f, 0.25f, 0.25f), Eigen::Vector3f(-20.25f, 0.25f, 0.25f)});
  EXPECT_EQ(map.At(Eigen::Vector3d(39.9, 0.25, 0.25)), State::kFree);
  EXPECT_EQ(map.At(Eigen::Vector3d(40.6, 0.25, 0.25)), State::kUnknown);
  EXPECT_EQ(map.At(Eigen::Vector3d(50.25, 0.25, 0.25)), State::kUnknown);
  EXPECT_EQ(map.At(Eigen::Vector3d(-20.25, 0.25, 0.25)), State::kOccupied);
  EXPECT_EQ(map.At(Eigen::Vector3d(-19.9, 0.25, 0.25)), State::kFree);
}

TEST(OccupancyMap, RaysAreClippedToTheWindow) {
  OccupancyMapParams p = SmallWindow();  // x in [-4, 4)
  OccupancyMap map(p);
  // From outside the window, through it, to outside again: free only inside, no hit.
  map.InsertFrame(Eigen::Vector3d(-10.05, 0.1, 0.1), {Eigen::Vector3f(10.05f, 0.1f, 0.1f)});
  EXPECT_EQ(map.At(Eigen::Vector3d(-3.9, 0.1, 0.1)), State::kFree);
  EXPECT_EQ(map.At(Eigen::Vector3d(3.9, 0.1, 0.1)), State::kFree);
  EXPECT_EQ(map.At(Eigen::Vector3d(10.05, 0.1, 0.1)), State::kUnknown);
  EXPECT_EQ(map.OccupiedVoxels().size(), 0u);
}

// Brute force: inflated iff some occupied voxel centre is within the radius of this centre.
void ExpectInflationAndDistanceMatchBruteForce(const OccupancyMap& map, unsigned seed) {
  const std::vector<VoxelKey> occupied = map.OccupiedVoxels();
  ASSERT_FALSE(occupied.empty());
  std::vector<Eigen::Vector3d> centres;
  for (const VoxelKey& k : occupied) centres.push_back(map.CenterOf(k));
  const double r = map.params().inflation_radius_m;
  const VoxelKey w = map.window_origin();
  int inflated = 0;
  for (int x = w.x; x < w.x + map.window_voxels()[0]; ++x)
    for (int y = w.y; y < w.y + map.window_voxels()[1]; ++y)
      for (int z = w.z; z < w.z + map.window_voxels()[2]; ++z) {
        const Eigen::Vector3d c = map.CenterOf(VoxelKey{x, y, z});
        bool truth = false;
        for (const Eigen::Vector3d& q : centres) truth |= (q - c).squaredNorm() <= r * r;
        ASSERT_EQ(map.IsOccupiedInflated(c), truth) << c.transpose();
        inflated += truth;
      }
  EXPECT_GT(inflated, static_cast<int>(occupied.size()));
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> ux(-5, 5), uy(-4, 4), uz(-2.5, 2.5);
  for (int i = 0; i < 3000; ++i) {
    const Eigen::Vector3d q(ux(rng), uy(rng), uz(rng));
    const double max_d = i % 3 == 0 ? 0.3 : 1.5;
    double truth = max_d;
    for (const Eigen::Vector3d& c : centres) truth = std::min(truth, (c - q).norm());
    ASSERT_NEAR(map.DistanceToNearestOccupied(q, max_d), truth, 1e-12) << q.transpose();
  }
}

TEST(OccupancyMap, InflationAndDistanceMatchBruteForce) {
  const OccupancyMapParams params = SmallWindow();
  OccupancyMap map(params);
  Room room;
  for (const Eigen::Vector3d& o : Poses()) map.InsertFrame(o, Scan(room, o, 3000, 5));
  ExpectInflationAndDistanceMatchBruteForce(map, 1);
  // Move a wall out: its voxels are seen free until they flip, and their inflation goes.
  const std::size_t before = map.OccupiedVoxels().size();
  room.hi.x() = 3.5;
  for (int k = 0; k < 12; ++k) {
    for (const Eigen::Vector3d& o : Poses()) map.InsertFrame(o, Scan(room, o, 3000, 100 + k));
  }
  EXPECT_FALSE(map.At(Eigen::Vector3d(2.3, 0.1, 1.0)) == State::kOccupied);
  EXPECT_NE(map.OccupiedVoxels().size(), before);
  ExpectInflationAndDistanceMatchBruteForce(map, 2);
}

// Recentering stamps the entering voxels' counters from the occupied voxels within reach
// (the inflation's offsets up to 2 voxels here): exact against brute force after moves in
// every direction, by one voxel and by several.
TEST(OccupancyMap, InflationStaysExactAcrossMovesWithAWiderRadius) {
  OccupancyMapParams params = SmallWindow();
  params.inflation_radius_m = 0.45;
  OccupancyMap map(params);
  const Room room;
  for (const Eigen::Vector3d& o : Poses()) map.InsertFrame(o, Scan(room, o, 3000, 21));
  ExpectInflationAndDistanceMatchBruteForce(map, 5);
  unsigned seed = 6;
  for (const Eigen::Vector3d& c : {Eigen::Vector3d(0.2, 0.0, 0.0), Eigen::Vector3d(-0.41, 0.63, -0.2),
                                   Eigen::Vector3d(1.3, -0.9, 0.65), Eigen::Vector3d(-1.7, 1.1, 0.0),
                                   Eigen::Vector3d(0.0, 0.0, 0.0)}) {
    map.Recenter(c);
    ExpectInflationAndDistanceMatchBruteForce(map, seed++);
  }
}

TEST(OccupancyMap, RollingWindowKeepsMemoryAndForgetsWhatLeft) {
  const OccupancyMapParams params = SmallWindow();
  OccupancyMap map(params);
  const Room room;
  for (const Eigen::Vector3d& o : Poses()) map.InsertFrame(o, Scan(room, o, 3000, 9));
  const std::size_t memory = map.memory_bytes();
  // Per voxel a float, a uint16 and three bits; the slot tables; the 27 inflation offsets.
  EXPECT_EQ(memory, 40u * 30u * 20u * 6u + 3u * (40u * 30u * 20u / 64u) * 8u + (40u + 30u + 20u) * 4u + 27u * 12u);
  const std::vector<VoxelKey> seen = map.OccupiedVoxels();

  // A small move: what stays in the window keeps its state; inflation stays exact.
  std::map<Key, State> before;
  for (int x = -20; x < 20; ++x)
    for (int y = -15; y < 15; ++y)
      for (int z = -10; z < 10; ++z) before[Key(x, y, z)] = map.At(map.CenterOf(VoxelKey{x, y, z}));
  map.Recenter(Eigen::Vector3d(1.05, -0.55, 0.45));
  for (const auto& [k, s] : before) {
    const VoxelKey v = V(k);
    EXPECT_EQ(map.At(map.CenterOf(v)), map.InWindow(v) ? s : State::kUnknown);
  }
  ExpectInflationAndDistanceMatchBruteForce(map, 3);

  // 100 m in 0.3 m steps, mapping a floor on the way, then back: memory never changes, and
  // the room, which left the window, is unknown when it re-enters.
  std::uint64_t version = map.version();
  for (int i = 1; i <= 334; ++i) {
    const Eigen::Vector3d c(0.3 * i, 0.1 * std::sin(0.1 * i), 0.0);
    map.Recenter(c);
    EXPECT_EQ(map.version(), ++version);
    if (i % 25 == 0) {
      Points floor;
      for (int j = 0; j < 200; ++j) floor.emplace_back(c.x() - 2 + 0.02 * j, c.y() + 0.013 * j - 1.3, -1.1f);
      map.InsertFrame(c, floor);
      ++version;
    }
    ASSERT_EQ(map.memory_bytes(), memory);
  }
  ExpectInflationAndDistanceMatchBruteForce(map, 4);
  for (int i = 333; i >= 0; i -= 7) map.Recenter(Eigen::Vector3d(0.3 * i, 0.0, 0.0));
  map.Recenter(Eigen::Vector3d::Zero());
  EXPECT_EQ(map.memory_bytes(), memory);
  for (const VoxelKey& k : seen) {
    ASSERT_TRUE(map.InWindow(k));
    EXPECT_EQ(map.At(map.CenterOf(k)), State::kUnknown);
    EXPECT_FALSE(map.IsOccupiedInflated(map.CenterOf(k)));
  }
  EXPECT_TRUE(map.OccupiedVoxels().empty());
  // A jump farther than the window clears everything at once.
  for (const Eigen::Vector3d& o : Poses()) map.InsertFrame(o, Scan(room, o, 500, 10));
  map.Recenter(Eigen::Vector3d(500.0, 0.0, 0.0));
  map.Recenter(Eigen::Vector3d::Zero());
  EXPECT_TRUE(map.OccupiedVoxels().empty());
  EXPECT_FALSE(map.IsOccupiedInflated(Eigen::Vector3d(2.3, 0.1, 1.0)));
}

TEST(OccupancyMap, InsertFrameRecenterAndQueriesAllocateNothing) {
  OccupancyMap map;
  const Room room;
  const std::vector<Eigen::Vector3d> poses = Poses();
  const Points points = Scan(room, poses[0], 5000, 21);
  map.InsertFrame(poses[0], points);
  long allocations = 0;
  double sum = 0;
  {
    spinner::testing::CountAllocations count;
    for (int k = 0; k < 3; ++k) {
      map.Recenter(Eigen::Vector3d(0.2 * k, 0.0, 0.0));
      map.InsertFrame(poses[k], points);
      sum += map.DistanceToNearestOccupied(Eigen::Vector3d(0.1, 0.2, 0.3), 2.0);
      sum += map.IsOccupiedInflated(Eigen::Vector3d(2.3, 0.1, 1.0)) ? 1 : 0;
    }
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_GT(sum, 0.0);
}

TEST(OccupancyMap, DefaultWindowIsFortyByFortyByTen) {
  OccupancyMap map;
  EXPECT_EQ(map.window_voxels(), (std::array<int, 3>{{200, 200, 50}}));
  EXPECT_EQ(map.At(Eigen::Vector3d(19.9, -19.9, 4.9)), State::kUnknown);
  EXPECT_EQ(map.DistanceToNearestOccupied(Eigen::Vector3d(100, 0, 0), 2.0), 2.0);
  EXPECT_EQ(map.DistanceToNearestOccupied(Eigen::Vector3d(0, 0, 0), 1e9), 1e9);
  EXPECT_FALSE(map.IsOccupiedInflated(Eigen::Vector3d(100, 0, 0)));
}

TEST(OccupancyMap, BadParametersAreClearErrors) {
  auto with = [](auto edit) {
    OccupancyMapParams p;
    edit(p);
    return p;
  };
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.resolution_m = 0; })),
                 "OccupancyMap: parameter resolution_m must be > 0", "got 0");
  EXPECT_MESSAGE(OccupancyMap(with([&](auto& p) { p.resolution_m = nan; })), "parameter resolution_m", "nan");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.window_size_m[2] = 0.1; })), "parameter window_size_m[2]",
                 ">= resolution_m", "got 0.1");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.window_size_m = {{1e4, 1e4, 1e4}}; })),
                 "parameter window_size_m", "2^31 voxels");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.log_odds_hit = -1; })), "parameter log_odds_hit must be > 0");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.log_odds_miss = 0.4; })), "parameter log_odds_miss must be < 0");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.free_threshold = 0.1; })), "parameter free_threshold must be < 0");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.occupied_threshold = 0; })),
                 "parameter occupied_threshold must be > 0");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.log_odds_min = -0.1; })), "parameter log_odds_min",
                 "<= free_threshold");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.log_odds_max = 0.5; })), "parameter log_odds_max",
                 ">= occupied_threshold");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.max_ray_length_m = 0; })), "parameter max_ray_length_m must be > 0");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.inflation_radius_m = -0.1; })), "parameter inflation_radius_m");
  EXPECT_MESSAGE(OccupancyMap(with([](auto& p) { p.inflation_radius_m = 7.0; })), "parameter inflation_radius_m",
                 "30 resolutions");
}

TEST(OccupancyMap, NonFiniteInputIsRejectedBeforeAnyChange) {
  OccupancyMap map(SmallWindow());
  const Eigen::Vector3d o(0.1, 0.1, 0.1);
  map.InsertFrame(o, {Eigen::Vector3f(1.5f, 0.3f, 0.5f)});
  const std::uint64_t version = map.version();
  const float nanf = std::numeric_limits<float>::quiet_NaN();
  const Points bad = {Eigen::Vector3f(1.5f, 0.3f, 0.5f), Eigen::Vector3f(1.0f, nanf, 0.0f)};
  EXPECT_THROW(map.InsertFrame(o, bad), std::invalid_argument);
  EXPECT_MESSAGE(map.InsertFrame(o, bad), "OccupancyMap::InsertFrame: points_W[1] is not finite",
                 "the frame was not inserted");
  EXPECT_MESSAGE(map.InsertFrame(Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0), {}),
                 "sensor_origin_W is not finite");
  EXPECT_MESSAGE(map.InsertFrame(Eigen::Vector3d(1e9, 0, 0), {}), "sensor_origin_W", "2^30 resolutions");
  EXPECT_EQ(map.version(), version);
  EXPECT_NEAR(map.LogOdds(Eigen::Vector3d(1.5, 0.3, 0.5)), 0.85, 1e-6);  // the first point was not inserted again
  EXPECT_MESSAGE(map.At(Eigen::Vector3d(0, std::nan(""), 0)), "query point p_W is not finite");
  EXPECT_MESSAGE(map.IsOccupiedInflated(Eigen::Vector3d(0, std::nan(""), 0)), "query point p_W is not finite");
  EXPECT_MESSAGE(map.DistanceToNearestOccupied(Eigen::Vector3d::Zero(), -1.0), "max_distance_m must be >= 0");
  EXPECT_MESSAGE(map.Recenter(Eigen::Vector3d(std::nan(""), 0, 0)), "OccupancyMap::Recenter: center_W");
}

}  // namespace
}  // namespace spinner::systems::mapping
