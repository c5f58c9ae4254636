// MincoTrajectory: the MINCO on the absolute clock, the holds of trajectory.h, and the
// waypoints-to-trajectory factory (time allocation + solve).
#include "spinner/systems/planning/minco_trajectory.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "spinner/optimization/time_allocation.h"
#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::planning {
namespace {

Eigen::Matrix3Xd Waypoints() {
  Eigen::Matrix3Xd w(3, 5);
  w.col(0) << 0.0, 0.0, 1.0;
  w.col(1) << 2.0, 0.0, 1.0;
  w.col(2) << 2.0, 3.0, 1.5;
  w.col(3) << 0.0, 3.0, 1.2;
  w.col(4) << 0.2, 0.1, 0.9;
  return w;
}

MincoTrajectoryOptions Options(int order) {
  MincoTrajectoryOptions o;
  o.order = order;
  o.start_time_s = 3.0;
  o.time_allocation.max_velocity_m_s = 1.5;
  o.time_allocation.max_acceleration_m_s2 = 2.0;
  return o;
}

class MincoTrajectoryOrderTest : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(JerkAndSnap, MincoTrajectoryOrderTest, ::testing::Values(3, 4));

TEST_P(MincoTrajectoryOrderTest, FactoryPassesThroughWaypointsAtAllocatedTimes) {
  const int s = GetParam();
  const Eigen::Matrix3Xd w = Waypoints();
  const MincoTrajectoryOptions options = Options(s);
  const auto trajectory = MakeMincoTrajectory(w, options);
  const Eigen::VectorXd durations =
      optimization::TrapezoidalTimeAllocation(w, options.time_allocation);
  ASSERT_EQ(trajectory->minco().num_pieces(), 4);
  EXPECT_EQ(trajectory->minco().order(), s);
  EXPECT_DOUBLE_EQ(trajectory->start_time(), 3.0);
  EXPECT_NEAR(trajectory->end_time(), 3.0 + durations.sum(), 1e-12);
  double t = options.start_time_s;
  for (int i = 0; i < 5; ++i) {
    const FlatOutput at = trajectory->Eval(t);
    EXPECT_LT((at.position - w.col(i)).norm(), 1e-9) << "waypoint " << i;
    if (i == 0 || i == 4) {  // rest to rest
      EXPECT_LT(at.velocity.norm(), 1e-9) << "waypoint " << i;
      EXPECT_LT(at.acceleration.norm(), 1e-9) << "waypoint " << i;
      if (s == 4) {
        EXPECT_LT(at.jerk.norm(), 1e-9) << "waypoint " << i;
      }
    } else {  // flown through, not stopped at
      EXPECT_GT(at.velocity.norm(), 1e-3) << "waypoint " << i;
    }
    if (i < 4) t += durations[i];
  }
}

TEST_P(MincoTrajectoryOrderTest, InteriorIsTheMincoOnTheShiftedClock) {
  const int s = GetParam();
  const auto trajectory = MakeMincoTrajectory(Waypoints(), Options(s));
  const optimization::Minco& minco = trajectory->minco();
  for (double local : {0.0, 0.37, 1.9, 4.4, minco.total_duration()}) {
    // (3 + local) - 3 may differ from local in the last bit: compare to 1e-10.
    const FlatOutput out = trajectory->Eval(3.0 + local);
    EXPECT_LT((out.position - minco.Eval(local, 0)).norm(), 1e-10);
    EXPECT_LT((out.velocity - minco.Eval(local, 1)).norm(), 1e-10);
    EXPECT_LT((out.acceleration - minco.Eval(local, 2)).norm(), 1e-10);
    EXPECT_LT((out.jerk - minco.Eval(local, 3)).norm(), 1e-10);
    EXPECT_LT((out.snap - minco.Eval(local, 4)).norm(), 1e-10);
  }
  // The derivatives are those of the position (central differences at an interior time).
  const double t = 4.1, h = 1e-4;
  const FlatOutput lo = trajectory->Eval(t - h), mid = trajectory->Eval(t);
  const FlatOutput hi = trajectory->Eval(t + h);
  EXPECT_LT(((hi.position - lo.position) / (2 * h) - mid.velocity).norm(), 1e-6);
  EXPECT_LT(((hi.velocity - lo.velocity) / (2 * h) - mid.acceleration).norm(), 1e-6);
  EXPECT_LT(((hi.acceleration - lo.acceleration) / (2 * h) - mid.jerk).norm(), 1e-5);
  EXPECT_LT(((hi.jerk - lo.jerk) / (2 * h) - mid.snap).norm(), 1e-4);
}

TEST_P(MincoTrajectoryOrderTest, HoldsTheEndPointsAtRest) {
  const int s = GetParam();
  const Eigen::Matrix3Xd w = Waypoints();
  const auto trajectory = MakeMincoTrajectory(w, Options(s));
  for (double t : {-1e9, 0.0, 2.999}) {
    const FlatOutput out = trajectory->Eval(t);
    EXPECT_LT((out.position - w.col(0)).norm(), 1e-12);
    EXPECT_EQ(out.velocity, Eigen::Vector3d::Zero());
    EXPECT_EQ(out.snap, Eigen::Vector3d::Zero());
  }
  for (double t : {trajectory->end_time() + 1e-9, trajectory->end_time() + 100.0, 1e12}) {
    const FlatOutput out = trajectory->Eval(t);
    EXPECT_LT((out.position - w.col(4)).norm(), 1e-9);
    EXPECT_EQ(out.velocity, Eigen::Vector3d::Zero());
    EXPECT_EQ(out.acceleration, Eigen::Vector3d::Zero());
    EXPECT_EQ(out.jerk, Eigen::Vector3d::Zero());
  }
}

TEST(MincoTrajectoryTest, MovingTailStopsDeadAfterTheEnd) {
  // A tail with v = (1, 0, 0): the trajectory ends moving, and the hold stops at p(T_sum).
  optimization::Minco minco(3, 2);
  Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, 3), tail = Eigen::Matrix3Xd::Zero(3, 3);
  tail.col(0) << 4.0, 0.0, 1.0;
  tail.col(1) << 1.0, 0.0, 0.0;
  const Eigen::Matrix3Xd mid = Eigen::Vector3d(2.0, 1.0, 1.0);
  minco.Generate(head, tail, mid, Eigen::Vector2d(1.5, 2.0));
  const MincoTrajectory trajectory(minco, -1.0);
  EXPECT_DOUBLE_EQ(trajectory.end_time(), 2.5);
  EXPECT_LT((trajectory.Eval(2.5).velocity - tail.col(1)).norm(), 1e-9);
  const FlatOutput after = trajectory.Eval(2.5 + 1e-6);
  EXPECT_LT((after.position - tail.col(0)).norm(), 1e-9);
  EXPECT_EQ(after.velocity, Eigen::Vector3d::Zero());
}

TEST(MincoTrajectoryTest, EvalDoesNotAllocate) {
  const auto trajectory = MakeMincoTrajectory(Waypoints(), Options(4));
  double sink = 0.0;
  long allocations = 0;
  {
    spinner::testing::CountAllocations count;
    for (int k = 0; k < 200; ++k) sink += trajectory->Eval(0.05 * k).snap.norm();
    allocations = count.count();
  }
  EXPECT_EQ(allocations, 0);
  EXPECT_TRUE(std::isfinite(sink));
}

TEST(MincoTrajectoryTest, BadInputsAreNamed) {
  const Eigen::Matrix3Xd w = Waypoints();
  MincoTrajectoryOptions options = Options(3);
  options.order = 2;
  EXPECT_MESSAGE(MakeMincoTrajectory(w, options), "MakeMincoTrajectory", "order is 2");
  options = Options(3);
  options.start_time_s = INFINITY;
  EXPECT_MESSAGE(MakeMincoTrajectory(w, options), "start_time_s");
  options = Options(3);
  options.time_allocation.max_velocity_m_s = -2.0;
  EXPECT_MESSAGE(MakeMincoTrajectory(w, options), "max_velocity_m_s is -2");
  EXPECT_MESSAGE(MakeMincoTrajectory(w.leftCols(1), Options(3)), "waypoints has 1 columns");
  Eigen::Matrix3Xd bad = w;
  bad(0, 3) = std::nan("");
  EXPECT_MESSAGE(MakeMincoTrajectory(bad, Options(3)), "waypoint 3 is not finite");
  const optimization::Minco unsolved(3, 2);
  EXPECT_MESSAGE(MincoTrajectory{unsolved}, "MincoTrajectory", "not solved");
  const auto trajectory = MakeMincoTrajectory(w, Options(3));
  EXPECT_MESSAGE(trajectory->Eval(std::nan("")), "t is NaN");
}

}  // namespace
}  // namespace spinner::systems::planning
