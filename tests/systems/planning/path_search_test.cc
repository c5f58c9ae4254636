// PathSearch on hand-made maps (obstacle_maps.h): the path stays out of the inflated occupancy
// and, against the true geometry, at least the inflation radius less a voxel's half diagonal
// from every surface; it is near-shortest on an empty map; it finds the gap in a wall; and it
// reports a blocked or unreachable goal as such.
#include "spinner/systems/planning/path_search.h"

#include <cmath>

#include <gtest/gtest.h>

#include "tests/systems/planning/obstacle_maps.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::planning {
namespace {

using mapping::OccupancyMap;
using spinner::testing::ObstacleWorld;

double Length(const std::vector<Eigen::Vector3d>& path) {
  double l = 0;
  for (std::size_t i = 1; i < path.size(); ++i) l += (path[i] - path[i - 1]).norm();
  return l;
}

// The smallest true clearance along the path's segments (sampled every 2 cm), away from the start.
double MinClearance(const ObstacleWorld& world, const std::vector<Eigen::Vector3d>& path) {
  double d = 1e9;
  for (std::size_t i = 1; i < path.size(); ++i) {
    const int n = std::max(1, static_cast<int>((path[i] - path[i - 1]).norm() / 0.02));
    for (int k = 0; k <= n; ++k) d = std::min(d, world.Distance(path[i - 1] + (path[i] - path[i - 1]) * k / n));
  }
  return d;
}

TEST(PathSearchTest, EmptyMapGivesANearStraightPath) {
  OccupancyMap map(spinner::testing::TestMapParams());
  map.Recenter(Eigen::Vector3d(0, 0, 1));
  PathSearch search;
  const Eigen::Vector3d start(0.05, 0.05, 1.05), goal(8.05, 3.05, 1.45);
  const PathSearch::Result r = search.Search(map, start, goal);
  ASSERT_EQ(r.status, PathSearch::Status::kFound);
  EXPECT_EQ(r.path.front(), start);
  EXPECT_EQ(r.path.back(), goal);
  // 26-connected moves on a lattice, found by weighted A*: within 15 % of the straight line
  // (measured 10 %; the shortcut below makes it straight).
  EXPECT_LT(Length(r.path), 1.15 * (goal - start).norm());
  std::vector<int> kept;
  const std::vector<Eigen::Vector3d> shortcut = search.ShortcutPath(map, r.path, &kept);
  ASSERT_EQ(shortcut.size(), 2u);  // free space: one segment
  EXPECT_EQ(kept.front(), 0);
  EXPECT_EQ(kept.back(), static_cast<int>(r.path.size()) - 1);
}

TEST(PathSearchTest, FindsTheGapInAWallAndKeepsItsDistance) {
  const ObstacleWorld world = spinner::testing::WallWithGap();
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(0, 0, 1.2));
  PathSearch search;
  const Eigen::Vector3d start(0.1, 0.1, 1.2), goal(10.1, 0.1, 1.2);
  const PathSearch::Result r = search.Search(map, start, goal);
  ASSERT_EQ(r.status, PathSearch::Status::kFound) << PathSearch::StatusName(r.status);
  // It crosses the wall's plane inside the gap.
  bool crossed = false;
  for (std::size_t i = 1; i < r.path.size(); ++i) {
    if (r.path[i - 1].x() < 5.15 && r.path[i].x() >= 5.15) {
      crossed = true;
      EXPECT_GT(r.path[i].y(), 1.5);
      EXPECT_LT(r.path[i].y(), 3.1);
    }
  }
  EXPECT_TRUE(crossed);
  // Inflation 0.35 m from voxel centres: a point of a free voxel is at least 0.35 - 0.17 (half
  // a voxel's diagonal) from a surface voxel's centre, which is within 0.17 of the surface.
  const double bound = map.params().inflation_radius_m - 2 * 0.5 * std::sqrt(3.0) * 0.2;
  EXPECT_GT(MinClearance(world, r.path), bound);
  std::vector<int> kept;
  const std::vector<Eigen::Vector3d> shortcut = search.ShortcutPath(map, r.path, &kept);
  EXPECT_GE(shortcut.size(), 3u);
  EXPECT_LT(shortcut.size(), r.path.size());
  EXPECT_GT(MinClearance(world, shortcut), bound);
  for (std::size_t i = 1; i < kept.size(); ++i) EXPECT_GT(kept[i], kept[i - 1]);
}

TEST(PathSearchTest, ThreadsAForestOfCylinders) {
  const ObstacleWorld world = spinner::testing::ForestOfCylinders();
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(7, 0, 1.2));
  PathSearch search;
  const Eigen::Vector3d start(0.0, 0.0, 1.2), goal(11.5, 0.0, 1.2);
  const PathSearch::Result r = search.Search(map, start, goal);
  ASSERT_EQ(r.status, PathSearch::Status::kFound) << PathSearch::StatusName(r.status);
  const double bound = map.params().inflation_radius_m - 2 * 0.5 * std::sqrt(3.0) * 0.2;
  EXPECT_GT(MinClearance(world, r.path), bound);
  EXPECT_LT(Length(r.path), 1.5 * (goal - start).norm());
  for (const Eigen::Vector3d& p : r.path) EXPECT_FALSE(map.IsOccupiedInflated(p)) << p.transpose();
}

TEST(PathSearchTest, ReportsABlockedGoalAndAnEnclosedOne) {
  ObstacleWorld world;
  // A closed 2 x 2 x 2 m cell around (8, 0, 1).
  world.boxes.push_back({{6.9, -1.1, -0.1}, {9.1, 1.1, 2.1}});
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(0, 0, 1));
  PathSearchParams p;
  p.vertical_band_m = 0.6;
  p.max_range_m = 4.0;  // a box the search can exhaust
  PathSearch search(p);
  const Eigen::Vector3d start(5, 0, 1);
  EXPECT_EQ(search.Search(map, start, Eigen::Vector3d(6.95, 0, 1)).status, PathSearch::Status::kGoalBlocked);
  // The cell's interior: never observed (unknown, so free), but walled in within the band.
  const PathSearch::Result r = search.Search(map, start, Eigen::Vector3d(8, 0, 1));
  EXPECT_EQ(r.status, PathSearch::Status::kNoPath) << PathSearch::StatusName(r.status);
  ASSERT_GE(r.path.size(), 2u);
  EXPECT_GT(r.remaining_m, 1.0);  // the nearest reachable point is outside the cell
  EXPECT_EQ(search.Search(map, start, Eigen::Vector3d(9.5, 3, 1)).status,
            PathSearch::Status::kGoalOutside);  // beyond max_range_m
  EXPECT_EQ(search.Search(map, Eigen::Vector3d(100, 0, 1), Eigen::Vector3d(101, 0, 1)).status,
            PathSearch::Status::kStartOutside);
}

TEST(PathSearchTest, AStartInsideNewlyInflatedSpaceCanLeave) {
  ObstacleWorld world;
  world.boxes.push_back({{1.0, -3.0, 0.0}, {1.2, 3.0, 3.0}});  // a wall 0.3 m from the start
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(0, 0, 1));
  const Eigen::Vector3d start(0.85, 0, 1.1);
  ASSERT_TRUE(map.IsOccupiedInflated(start));
  PathSearch search;
  const PathSearch::Result r = search.Search(map, start, Eigen::Vector3d(-3, 0, 1.1));
  EXPECT_EQ(r.status, PathSearch::Status::kFound);
}

TEST(PathSearchTest, RejectsBadParametersAndPoints) {
  PathSearchParams p;
  p.heuristic_weight = 0.5;
  EXPECT_MESSAGE(PathSearch{p}, "heuristic_weight");
  p = PathSearchParams();
  p.max_expansions = 0;
  EXPECT_MESSAGE(PathSearch{p}, "max_expansions");
  OccupancyMap map(spinner::testing::TestMapParams());
  PathSearch search;
  EXPECT_MESSAGE(search.Search(map, Eigen::Vector3d(NAN, 0, 0), Eigen::Vector3d::Zero()), "start", "not finite");
}

}  // namespace
}  // namespace spinner::systems::planning
