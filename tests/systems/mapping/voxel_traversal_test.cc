// SegmentTraversal against the brute-force set of voxels a segment meets
// (segment_voxels.h: dense samples, then an exact slab test per candidate), for
// random segments, segments along the axes, and segments through voxel edges and
// corners on dyadic grids, where every boundary time is exact.
#include "spinner/systems/mapping/voxel_traversal.h"

#include <cstdlib>
#include <random>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "tests/systems/mapping/segment_voxels.h"

namespace spinner::systems::mapping {
namespace {

using testing::BruteForceSegmentVoxels;
using testing::Key;

// Next() and ForEach() (the map's loop) must visit the same voxels.
std::vector<Key> Traverse(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double res) {
  std::vector<Key> out;
  SegmentTraversal walk(a, b, res);
  for (;;) {
    out.emplace_back(walk.key().x, walk.key().y, walk.key().z);
    if (walk.Next() == 0) break;
    if (out.size() > 100000) break;  // a runaway traversal fails below
  }
  std::vector<Key> each;
  SegmentTraversal walk2(a, b, res);
  walk2.ForEach([&](int x, int y, int z) {
    each.emplace_back(x, y, z);
    return each.size() <= 100000;
  });
  EXPECT_EQ(each, out);
  return out;
}

// The traversal equals the brute-force set, starts at key(a), ends at key(b), visits each
// voxel once, and moves to a face-, edge- or corner-neighbour at each step.
void ExpectMatches(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double res) {
  SCOPED_TRACE(::testing::Message() << "a = " << a.transpose() << ", b = " << b.transpose() << ", res = " << res);
  const std::vector<Key> visited = Traverse(a, b, res);
  const std::set<Key> truth = BruteForceSegmentVoxels(a, b, res);
  const std::set<Key> as_set(visited.begin(), visited.end());
  EXPECT_EQ(as_set.size(), visited.size()) << "a voxel visited twice";
  EXPECT_EQ(as_set, truth);
  const VoxelKey ka = KeyOf(a, res), kb = KeyOf(b, res);
  EXPECT_EQ(visited.front(), Key(ka.x, ka.y, ka.z));
  EXPECT_EQ(visited.back(), Key(kb.x, kb.y, kb.z));
  for (std::size_t i = 1; i < visited.size(); ++i) {
    EXPECT_LE(std::abs(std::get<0>(visited[i]) - std::get<0>(visited[i - 1])), 1);
    EXPECT_LE(std::abs(std::get<1>(visited[i]) - std::get<1>(visited[i - 1])), 1);
    EXPECT_LE(std::abs(std::get<2>(visited[i]) - std::get<2>(visited[i - 1])), 1);
  }
}

TEST(SegmentTraversal, RandomSegmentsMatchBruteForce) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (double res : {0.2, 0.25, 0.37}) {
    for (int i = 0; i < 700; ++i) {
      const Eigen::Vector3d a(u(rng), u(rng), u(rng));
      const Eigen::Vector3d b = i % 7 == 0 ? a + 0.1 * Eigen::Vector3d(u(rng), u(rng), u(rng))  // short ones
                                           : Eigen::Vector3d(u(rng), u(rng), u(rng));
      ExpectMatches(a, b, res);
    }
  }
}

TEST(SegmentTraversal, AxisAlignedSegmentsMatchBruteForce) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-3.0, 3.0);
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d a(u(rng), u(rng), u(rng));
    for (int axis = 0; axis < 3; ++axis) {
      Eigen::Vector3d b = a;
      b[axis] = u(rng);
      ExpectMatches(a, b, 0.2);
      ExpectMatches(a, b, 0.25);
    }
    // In a plane of two axes.
    Eigen::Vector3d b(u(rng), u(rng), a.z());
    ExpectMatches(a, b, 0.25);
  }
  // Along an axis on a voxel boundary, both directions (the boundary belongs to the upper voxel).
  ExpectMatches(Eigen::Vector3d(0.5, 0.25, 0.125), Eigen::Vector3d(2.5, 0.25, 0.125), 0.25);
  ExpectMatches(Eigen::Vector3d(2.5, 0.25, 0.125), Eigen::Vector3d(0.5, 0.25, 0.125), 0.25);
  ExpectMatches(Eigen::Vector3d(0.5, 0.25, 0.5), Eigen::Vector3d(0.5, 0.25, -1.0), 0.25);
}

TEST(SegmentTraversal, SegmentsThroughEdgesAndCorners) {
  const double res = 0.25;
  // The main diagonal through corners: only the voxels on the diagonal, none beside it.
  {
    const std::vector<Key> v = Traverse(Eigen::Vector3d(0.125, 0.125, 0.125), Eigen::Vector3d(0.875, 0.875, 0.875), res);
    EXPECT_EQ(v, (std::vector<Key>{{0, 0, 0}, {1, 1, 1}, {2, 2, 2}, {3, 3, 3}}));
  }
  // Downwards through corners: the corner point belongs to the upper voxel, left just after.
  {
    const std::vector<Key> v = Traverse(Eigen::Vector3d(0.875, 0.875, 0.875), Eigen::Vector3d(0.125, 0.125, 0.125), res);
    EXPECT_EQ(v, (std::vector<Key>{{3, 3, 3}, {2, 2, 2}, {1, 1, 1}, {0, 0, 0}}));
  }
  // Up in x, down in y through an edge: the voxel holding the edge point is visited.
  {
    const std::vector<Key> v = Traverse(Eigen::Vector3d(0.125, 0.375, 0.1), Eigen::Vector3d(0.375, 0.125, 0.1), res);
    EXPECT_EQ(v, (std::vector<Key>{{0, 1, 0}, {1, 1, 0}, {1, 0, 0}}));
  }
  ExpectMatches(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(1.0, 0.5, 0.25), res);
  ExpectMatches(Eigen::Vector3d(1.0, 0.5, 0.25), Eigen::Vector3d(0.0, 0.0, 0.0), res);
  ExpectMatches(Eigen::Vector3d(0.0, 0.0, 0.0), Eigen::Vector3d(0.0, 0.0, 0.0), res);

  // Random dyadic segments: start on a 1/64 lattice, direction components 0 or +-2^e, so
  // every boundary time is a dyadic number and ties are exact in the DDA and in the slab test
  // alike; many start, end or pass on boundaries, edges and corners.
  std::mt19937 rng(3);
  std::uniform_int_distribution<int> lattice(-128, 128), expo(-3, 2), sign(0, 2);
  for (int i = 0; i < 4000; ++i) {
    const Eigen::Vector3d a(lattice(rng) / 64.0, lattice(rng) / 64.0, lattice(rng) / 64.0);
    Eigen::Vector3d d;
    for (int k = 0; k < 3; ++k) d[k] = (sign(rng) - 1) * std::ldexp(1.0, expo(rng));
    ExpectMatches(a, a + d, res);
    ExpectMatches(a, a + d, 0.5);
    ExpectMatches(a, a + d, 0.125);
  }
}

}  // namespace
}  // namespace spinner::systems::mapping
