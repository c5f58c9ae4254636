// LocalPlanner as a block under the Simulator, its map and goal fixed by the test: it plans
// towards the goal at >= 10 Hz, splices every new trajectory C2 (here C3) into the committed
// one, replans as soon as a new obstacle appears across the committed trajectory, and the new
// trajectory avoids it; with no way out it brakes. WaypointMission hands out its goals in turn.
#include "spinner/systems/planning/local_planner.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/planning/spliced_trajectory.h"
#include "spinner/systems/planning/waypoint_mission.h"
#include "tests/systems/planning/obstacle_maps.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::planning {
namespace {

using mapping::OccupancyMap;
using mapping::OccupancyMapHandle;

struct PlannerRun {
  std::shared_ptr<OccupancyMap> map = std::make_shared<OccupancyMap>(spinner::testing::TestMapParams());
  std::uint64_t version = 1;
  LocalPlanner planner;
  std::unique_ptr<Simulator> sim;
  // Every splice seen: the committed trajectory before and after, and the splice time.
  struct Splice {
    std::shared_ptr<const Trajectory> before, after;
    double ts;
  };
  std::vector<Splice> splices;
  std::shared_ptr<const Trajectory> last;

  PlannerRun(const Eigen::Vector3d& start, const Eigen::Vector3d& goal, const LocalPlannerParams& p = {})
      : planner(std::make_shared<HoverTrajectory>(start), p) {
    map->Recenter(start);
    sim = std::make_unique<Simulator>(planner);
    planner.get_goal_input_port().FixValue(&sim->get_mutable_context(), Eigen::Vector4d(goal.x(), goal.y(), goal.z(), 1));
    Publish();
    last = Handle().trajectory;
  }
  void Publish() { planner.get_map_input_port().FixValue(&sim->get_mutable_context(), OccupancyMapHandle{map, ++version}); }
  const TrajectoryHandle& Handle() const {
    return planner.get_trajectory_output_port().Eval<TrajectoryHandle>(sim->get_context());
  }
  Eigen::VectorXd Status() const { return planner.get_status_output_port().Eval(sim->get_context()); }
  void AdvanceTo(double t_end) {
    for (double t = sim->get_context().get_time() + 0.01; t <= t_end + 1e-9; t += 0.01) {
      sim->AdvanceTo(t);
      const std::shared_ptr<const Trajectory>& now = Handle().trajectory;
      if (now != last) {
        splices.push_back({last, now, Status()[kPlannerLastSplice]});
        last = now;
      }
    }
  }
};

void ExpectContinuous(const PlannerRun& run) {
  for (const PlannerRun::Splice& s : run.splices) {
    const FlatOutput a = s.before->Eval(s.ts), b = s.after->Eval(s.ts);
    EXPECT_LT((a.position - b.position).norm(), 1e-9) << "splice at " << s.ts;
    EXPECT_LT((a.velocity - b.velocity).norm(), 1e-9) << "splice at " << s.ts;
    EXPECT_LT((a.acceleration - b.acceleration).norm(), 1e-8) << "splice at " << s.ts;
    EXPECT_LT((a.jerk - b.jerk).norm(), 1e-7) << "splice at " << s.ts;
  }
}

TEST(LocalPlannerTest, PlansTowardsTheGoalAndSplicesContinuously) {
  const Eigen::Vector3d start(0, 0, 1.2), goal(30, 4, 1.2);
  PlannerRun run(start, goal);
  run.AdvanceTo(3.0);
  const Eigen::VectorXd s = run.Status();
  // 20 Hz checks, a plan every 0.1 s while the trajectory does not end at the goal (beyond
  // the 10 m horizon it cannot): ~30 in 3 s.
  EXPECT_GE(s[kPlannerPlans], 28);
  EXPECT_EQ(s[kPlannerFailures], 0);
  EXPECT_EQ(s[kPlannerBrakes], 0);
  EXPECT_GE(run.splices.size(), 28u);
  ExpectContinuous(run);
  // Each plan takes effect latency_s after its trigger.
  EXPECT_NEAR(s[kPlannerLastSplice] - run.planner.params().latency_s, 2.95, 0.051);
  // Flying towards the goal: after 3 s the reference has moved along the line to it.
  const Trajectory& t = *run.Handle().trajectory;
  const Eigen::Vector3d p = t.Eval(3.0).position;
  EXPECT_GT(p.x(), 1.5);
  EXPECT_NEAR(p.y() / p.x(), 4.0 / 30.0, 0.02);
  const Eigen::Vector3d end = t.Eval(t.end_time()).position;
  EXPECT_NEAR((end - p).norm(), 10.0, 3.0);  // the local goal, one horizon ahead of the plan
  EXPECT_EQ(run.planner.plan_ms(run.sim->get_context()).size(), static_cast<std::size_t>(s[kPlannerAttempts]));
}

TEST(LocalPlannerTest, ANewObstacleAcrossTheTrajectoryTriggersAReplanThatAvoidsIt) {
  const Eigen::Vector3d start(0, 0, 1.2), goal(9, 0, 1.2);
  PlannerRun run(start, goal);
  run.AdvanceTo(1.0);
  // Within the horizon: the committed trajectory ends at the goal, and no periodic replan follows.
  const double plans = run.Status()[kPlannerPlans];
  run.AdvanceTo(1.5);
  EXPECT_EQ(run.Status()[kPlannerPlans], plans);
  const auto before = run.Handle().trajectory;
  // A wall appears across it (x = 5, with a gap at y in [1.5, 3.1]).
  const spinner::testing::ObstacleWorld wall = spinner::testing::WallWithGap();
  wall.InsertInto(run.map.get(), start);
  run.map->Recenter(start);
  bool crossed = false;
  for (double t = 1.5; t < before->end_time(); t += 0.01) crossed |= run.map->IsOccupiedInflated(before->Eval(t).position);
  ASSERT_TRUE(crossed);
  run.Publish();
  run.AdvanceTo(1.56);  // the next update
  const Eigen::VectorXd s = run.Status();
  EXPECT_EQ(s[kPlannerCollisionTriggers], 1);
  EXPECT_EQ(s[kPlannerPlans], plans + 1);
  const auto after = run.Handle().trajectory;
  ASSERT_NE(after, before);
  double clearance = 1e9;
  for (double t = 1.6; t <= after->end_time(); t += 0.01) {
    const Eigen::Vector3d p = after->Eval(t).position;
    EXPECT_FALSE(run.map->IsOccupiedInflated(p)) << "t = " << t;
    clearance = std::min(clearance, wall.Distance(p));
  }
  EXPECT_GT(clearance, 0.2);  // measured 0.29 m
  EXPECT_LT((after->Eval(after->end_time()).position - goal).norm(), 1e-6);
  ExpectContinuous(run);
}

TEST(LocalPlannerTest, BrakesWhenBoxedIn) {
  const Eigen::Vector3d start(0, 0, 1.2), goal(9, 0, 1.2);
  LocalPlannerParams p;
  p.search.vertical_band_m = 0.5;
  PlannerRun run(start, goal, p);
  run.AdvanceTo(2.0);  // moving at cruise towards the goal
  const double speed = run.Handle().trajectory->Eval(2.0).velocity.norm();
  ASSERT_GT(speed, 1.0);
  // A tight box around the vehicle: a wall 1.5 m ahead, the nearest point it can reach less
  // than min_progress_m (1 m) ahead, nowhere to go.
  spinner::testing::ObstacleWorld box;
  const Eigen::Vector3d here = run.Handle().trajectory->Eval(2.0).position;
  box.boxes.push_back({here + Eigen::Vector3d(1.5, -1.5, -1.2), here + Eigen::Vector3d(1.7, 1.5, 2)});
  box.boxes.push_back({here + Eigen::Vector3d(-1.5, -1.5, -1.2), here + Eigen::Vector3d(1.7, -1.3, 2)});
  box.boxes.push_back({here + Eigen::Vector3d(-1.5, 1.3, -1.2), here + Eigen::Vector3d(1.7, 1.5, 2)});
  box.boxes.push_back({here + Eigen::Vector3d(-1.7, -1.5, -1.2), here + Eigen::Vector3d(-1.5, 1.5, 2)});
  box.InsertInto(run.map.get(), here);
  run.Publish();
  run.AdvanceTo(2.2);
  const Eigen::VectorXd s = run.Status();
  EXPECT_GE(s[kPlannerFailures], 1);
  EXPECT_GE(s[kPlannerBrakes], 1);
  const Trajectory& t = *run.Handle().trajectory;
  const Eigen::Vector3d stop = t.Eval(t.end_time()).position;
  // Stops short of the wall ahead: 0.94 v^2 / a_brake = 0.8 m plus the latency's 0.08 m.
  EXPECT_LT(stop.x(), here.x() + 1.5 - 0.2);
  EXPECT_LT(t.Eval(t.end_time()).velocity.norm(), 1e-9);
  ExpectContinuous(run);
}

TEST(LocalPlannerTest, RejectsBadParameters) {
  LocalPlannerParams p;
  p.horizon_m = 20.0;  // beyond the search's range
  EXPECT_MESSAGE(LocalPlanner(std::make_shared<HoverTrajectory>(Eigen::Vector3d::Zero()), p), "horizon_m",
                 "max_range_m");
  EXPECT_MESSAGE(LocalPlanner(nullptr), "initial trajectory");
}

TEST(WaypointMissionTest, HandsOutItsGoalsInTurn) {
  WaypointMissionParams p;
  p.waypoints.resize(3, 3);
  p.waypoints << 5, 10, 20,  //
      0, 0, 5,               //
      1, 1, 1;
  WaypointMission mission(p);
  Simulator sim(mission);
  const auto fix = [&](const Eigen::Vector3d& pos) {
    Eigen::VectorXd est = Eigen::VectorXd::Zero(13);
    est.head<3>() = pos;
    mission.get_estimate_input_port().FixValue(&sim.get_mutable_context(), est);
  };
  const auto goal = [&] { return Eigen::Vector4d(mission.get_goal_output_port().Eval(sim.get_context())); };
  fix(Eigen::Vector3d(0, 0, 1));
  sim.AdvanceTo(0.2);
  EXPECT_EQ(goal(), Eigen::Vector4d(5, 0, 1, 0));
  fix(Eigen::Vector3d(4.0, 0.5, 1));  // within 1.5 m of the first
  sim.AdvanceTo(0.4);
  EXPECT_EQ(goal(), Eigen::Vector4d(10, 0, 1, 0));
  fix(Eigen::Vector3d(9.5, 0, 1));
  sim.AdvanceTo(0.6);
  EXPECT_EQ(goal(), Eigen::Vector4d(20, 5, 1, 1));  // the last
  EXPECT_EQ(mission.get_status_output_port().Eval(sim.get_context())[kMissionReached], 0);
  fix(Eigen::Vector3d(19.9, 5, 1.1));
  sim.AdvanceTo(0.8);
  EXPECT_EQ(mission.get_status_output_port().Eval(sim.get_context())[kMissionReached], 1);
  // Before its start time the mission has no goal (NaN), so a planner holds the start.
  WaypointMissionParams later = p;
  later.start_time_s = 2.0;
  WaypointMission waiting(later);
  Simulator wait_sim(waiting);
  Eigen::VectorXd est = Eigen::VectorXd::Zero(13);
  waiting.get_estimate_input_port().FixValue(&wait_sim.get_mutable_context(), est);
  wait_sim.AdvanceTo(1.0);
  EXPECT_TRUE(waiting.get_goal_output_port().Eval(wait_sim.get_context()).hasNaN());
  wait_sim.AdvanceTo(2.1);
  EXPECT_EQ(Eigen::Vector4d(waiting.get_goal_output_port().Eval(wait_sim.get_context())), Eigen::Vector4d(5, 0, 1, 0));
  WaypointMissionParams bad = p;
  bad.waypoints(1, 1) = NAN;
  EXPECT_MESSAGE(WaypointMission{bad}, "waypoint 1");
}

}  // namespace
}  // namespace spinner::systems::planning
