// LocalTrajectoryOptimizer on hand-made maps: the MINCO it returns starts exactly in the head
// state, ends at rest at the goal, never enters the inflated occupancy, keeps a true clearance
// from the obstacles' exact geometry, and stays within its velocity, acceleration and tilt
// limits -- from rest and from a head already moving towards an obstacle.
#include "spinner/systems/planning/local_trajectory.h"

#include <cmath>

#include <gtest/gtest.h>

#include "spinner/systems/planning/path_search.h"
#include "tests/systems/planning/obstacle_maps.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::planning {
namespace {

using mapping::OccupancyMap;
using spinner::testing::ObstacleWorld;

struct Plan {
  LocalTrajectoryOptimizer::Result result;
  optimization::Minco minco{4};
};

Plan PlanOn(const OccupancyMap& map, const Eigen::Matrix3Xd& head, const Eigen::Vector3d& goal,
            const LocalTrajectoryParams& params = {}) {
  PathSearch search;
  const PathSearch::Result found = search.Search(map, head.col(0), goal);
  EXPECT_EQ(found.status, PathSearch::Status::kFound) << PathSearch::StatusName(found.status);
  std::vector<int> kept;
  search.ShortcutPath(map, found.path, &kept);
  LocalTrajectoryOptimizer optimizer(params);
  Plan plan;
  plan.result = optimizer.Optimize(map, head, found.path, kept);
  plan.minco = optimizer.minco();
  return plan;
}

Eigen::Matrix3Xd RestHead(const Eigen::Vector3d& p) {
  Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, 4);
  head.col(0) = p;
  return head;
}

// Checks every property of the file comment; returns the smallest true clearance.
double CheckPlan(const Plan& plan, const OccupancyMap& map, const ObstacleWorld& world, const Eigen::Matrix3Xd& head,
                 const Eigen::Vector3d& goal, const LocalTrajectoryParams& p) {
  EXPECT_EQ(plan.result.status, LocalTrajectoryOptimizer::Status::kOk)
      << LocalTrajectoryOptimizer::StatusName(plan.result.status) << " after " << plan.result.rounds << " rounds";
  const optimization::Minco& m = plan.minco;
  for (int r = 0; r < 4; ++r) EXPECT_LT((m.Eval(0.0, r) - head.col(r)).norm(), 1e-6) << "head derivative " << r;
  const double T = m.total_duration();
  EXPECT_LT((m.Eval(T, 0) - goal).norm(), 1e-6);
  for (int r = 1; r < 4; ++r) EXPECT_LT(m.Eval(T, r).norm(), 1e-6) << "tail derivative " << r;
  double clearance = 1e9;
  for (double t = 0; t <= T; t += 0.005) {
    const optimization::MincoSample x = m.EvalSample(t);
    if ((x.position - head.col(0)).norm() > p.start_escape_radius_m) {
      EXPECT_FALSE(map.IsOccupiedInflated(x.position)) << "t = " << t << ": " << x.position.transpose();
    }
    clearance = std::min(clearance, world.Distance(x.position));
    // The limits hold at the optimizer's samples; between them (every 2.5 cm of path) they
    // can exceed by the change over half a sample step: allow 2 %.
    EXPECT_LE(x.velocity.norm(), 1.02 * p.max_velocity_m_s) << "t = " << t;
    EXPECT_LE(x.acceleration.norm(), 1.02 * p.max_acceleration_m_s2) << "t = " << t;
    const double tilt = std::atan2(x.acceleration.head<2>().norm(), p.gravity_m_s2 + x.acceleration.z());
    EXPECT_LE(tilt * 180 / M_PI, 1.02 * p.max_tilt_deg);
  }
  return clearance;
}

TEST(LocalTrajectoryTest, ThroughTheGapFromRest) {
  const ObstacleWorld world = spinner::testing::WallWithGap();
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(0, 0, 1.2));
  const Eigen::Matrix3Xd head = RestHead(Eigen::Vector3d(0.1, 0.1, 1.2));
  const Eigen::Vector3d goal(10.1, 0.1, 1.2);
  const LocalTrajectoryParams p;
  const Plan plan = PlanOn(map, head, goal, p);
  const double clearance = CheckPlan(plan, map, world, head, goal, p);
  // Measured 0.29 m (the gap's edges; the inflation is 0.35 m from voxel centres).
  EXPECT_GT(clearance, 0.2);
  // Cruising at 1.5 m/s over ~11 m: not a crawl (measured 10.9 s).
  EXPECT_LT(plan.minco.total_duration(), 16.0);
}

TEST(LocalTrajectoryTest, ThroughAForestFromAMovingHead) {
  const ObstacleWorld world = spinner::testing::ForestOfCylinders();
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(7, 0, 1.2));
  Eigen::Matrix3Xd head = RestHead(Eigen::Vector3d(0.0, 0.0, 1.2));
  head.col(1) = Eigen::Vector3d(1.5, 0.3, 0.0);
  head.col(2) = Eigen::Vector3d(0.5, -0.2, 0.1);
  head.col(3) = Eigen::Vector3d(0.2, 0.1, 0.0);
  const Eigen::Vector3d goal(11.5, 0.0, 1.2);
  const LocalTrajectoryParams p;
  const Plan plan = PlanOn(map, head, goal, p);
  EXPECT_GT(CheckPlan(plan, map, world, head, goal, p), 0.2);
}

// A weak vehicle: the collective thrust per unit mass at most g + 1 m/s^2. The times stretch
// until the plan stays within it (and within the other limits).
TEST(LocalTrajectoryTest, StaysWithinTheThrustLimit) {
  const ObstacleWorld world = spinner::testing::WallWithGap();
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(0, 0, 1.2));
  const Eigen::Matrix3Xd head = RestHead(Eigen::Vector3d(0.1, 0.1, 1.2));
  LocalTrajectoryParams p;
  p.max_thrust_acceleration_m_s2 = p.gravity_m_s2 + 1.0;
  const Plan plan = PlanOn(map, head, Eigen::Vector3d(10.1, 0.1, 1.2), p);
  ASSERT_EQ(plan.result.status, LocalTrajectoryOptimizer::Status::kOk);
  EXPECT_LE(plan.result.max_thrust_acceleration_m_s2, p.max_thrust_acceleration_m_s2);
  for (double t = 0; t <= plan.minco.total_duration(); t += 0.005) {
    const Eigen::Vector3d a = plan.minco.Eval(t, 2) + Eigen::Vector3d(0, 0, p.gravity_m_s2);
    EXPECT_LE(a.norm(), 1.01 * p.max_thrust_acceleration_m_s2) << "t = " << t;
  }
  p.max_thrust_acceleration_m_s2 = 5.0;  // cannot even hover
  EXPECT_MESSAGE(LocalTrajectoryOptimizer{p}, "max_thrust_acceleration_m_s2");
}

TEST(LocalTrajectoryTest, MinimumJerkHasItsOwnHead) {
  const ObstacleWorld world = spinner::testing::WallWithGap();
  OccupancyMap map(spinner::testing::TestMapParams());
  world.InsertInto(&map, Eigen::Vector3d(0, 0, 1.2));
  LocalTrajectoryParams p;
  p.order = 3;
  Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, 3);
  head.col(0) = Eigen::Vector3d(0.1, 0.1, 1.2);
  PathSearch search;
  const PathSearch::Result found = search.Search(map, head.col(0), Eigen::Vector3d(10.1, 0.1, 1.2));
  std::vector<int> kept;
  search.ShortcutPath(map, found.path, &kept);
  LocalTrajectoryOptimizer optimizer(p);
  EXPECT_EQ(optimizer.Optimize(map, head, found.path, kept).status, LocalTrajectoryOptimizer::Status::kOk);
  EXPECT_EQ(optimizer.minco().order(), 3);
  EXPECT_MESSAGE(optimizer.Optimize(map, Eigen::Matrix3Xd::Zero(3, 4), found.path, kept), "head must be 3 x 3");
}

TEST(LocalTrajectoryTest, BrakingStopsWithinItsDistance) {
  Eigen::Matrix3Xd head = RestHead(Eigen::Vector3d(1, 2, 1.5));
  head.col(1) = Eigen::Vector3d(2.0, 0.0, 0.0);
  const optimization::Minco m = MakeBrakingTrajectory(head, 2.5);
  for (int r = 0; r < 4; ++r) EXPECT_LT((m.Eval(0.0, r) - head.col(r)).norm(), 1e-9);
  const double T = m.total_duration();
  EXPECT_NEAR(T, 1.875 * 2.0 / 2.5, 1e-12);
  EXPECT_LT((m.Eval(T, 0) - Eigen::Vector3d(1 + 1.5, 2, 1.5)).norm(), 1e-9);  // v T / 2 = 1.5 m
  EXPECT_LT(m.Eval(T, 1).norm(), 1e-9);
  double decel = 0;
  for (double t = 0; t <= T; t += 0.001) {
    EXPECT_GE(m.Eval(t, 1).x(), -1e-9) << "t = " << t;  // never backwards: no overshoot
    decel = std::max(decel, -m.Eval(t, 2).x());
  }
  EXPECT_NEAR(decel, 2.5, 0.01);
  EXPECT_MESSAGE(MakeBrakingTrajectory(head, 0.0), "brake_m_s2");
}

TEST(LocalTrajectoryTest, RejectsBadParameters) {
  LocalTrajectoryParams p;
  p.max_velocity_m_s = 1.0;  // below cruise
  EXPECT_MESSAGE(LocalTrajectoryOptimizer{p}, "max_velocity_m_s", "cruise");
  p = LocalTrajectoryParams();
  p.order = 5;
  EXPECT_MESSAGE(LocalTrajectoryOptimizer{p}, "order");
}

}  // namespace
}  // namespace spinner::systems::planning
