// FlightSupervisor under the Simulator, its link health and estimate fixed by the test: the
// ends of a flight (mission end, a short and a long link gap, a hard loss, no FCU at all, a
// landing that does not touch down, a broken estimate) and the descent it commands, checked
// against the limits and the end point it promises.
#include "spinner/systems/hardware/flight_supervisor.h"

#include <cmath>
#include <limits>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/hardware/fcu_blocks.h"
#include "spinner/systems/planning/trajectory.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::hardware {
namespace {

using planning::TrajectoryHandle;
using vehicle::BodyState;

constexpr double kInf = std::numeric_limits<double>::infinity();

FlightSupervisorParams Params() {
  FlightSupervisorParams p;
  p.mission_end_s = 3.0;
  p.hold_s = 0.5;
  p.cut_after_s = 2.0;
  p.first_frame_timeout_s = 2.0;
  p.touchdown_z_m = 0.09;
  return p;
}

struct SupervisedRun {
  explicit SupervisedRun(const FlightSupervisorParams& p)
      : supervisor(
            p, [this](double t, FlightEndCause c) { cuts.emplace_back(t, c); },
            [this] { return land_requested; }),
        sim(supervisor) {
    SetLink(kInf, 0.0);
    SetEstimate(Eigen::Vector3d(26.0, 7.5, 1.2), 0.0);
  }
  void SetLink(double age, double frames) {
    Eigen::Vector4d h = Eigen::Vector4d::Zero();
    h[FcuLinkHealth::kAge] = age;
    h[FcuLinkHealth::kFrames] = frames;
    supervisor.get_link_health_input_port().FixValue(&sim.get_mutable_context(), h);
  }
  void SetEstimate(const Eigen::Vector3d& p, double vz) {
    Eigen::VectorXd x = Eigen::VectorXd::Zero(BodyState::kSize);
    BodyState::Position(x) = p;
    x[BodyState::kQuaternion] = 1.0;
    x[BodyState::kVelocity + 2] = vz;
    supervisor.get_estimate_input_port().FixValue(&sim.get_mutable_context(), x);
  }
  Eigen::VectorXd Status() const { return supervisor.get_status_output_port().Eval(sim.get_context()); }
  FlightMode Mode() const { return static_cast<FlightMode>(static_cast<int>(Status()[FlightSupervisor::kMode])); }
  double Cut() const { return supervisor.get_cut_output_port().Eval(sim.get_context())[0]; }
  const TrajectoryHandle& Handle() const {
    return supervisor.get_trajectory_output_port().Eval<TrajectoryHandle>(sim.get_context());
  }

  std::vector<std::pair<double, FlightEndCause>> cuts;
  bool land_requested = false;  // what the supervisor's land request reports
  FlightSupervisor supervisor;
  Simulator sim;
};

TEST(FlightSupervisorTest, FliesThroughAShortGapLandsAtTheMissionEndAndCutsOnTheGround) {
  SupervisedRun run(Params());
  run.sim.AdvanceTo(0.5);  // no FCU frame yet
  EXPECT_EQ(run.Mode(), FlightMode::kWaiting);
  run.SetLink(0.005, 5.0);
  run.sim.AdvanceTo(1.0);
  EXPECT_EQ(run.Mode(), FlightMode::kFlying);
  EXPECT_EQ(run.Handle().trajectory, nullptr);  // the stack's own mission
  run.SetLink(0.3, 5.0);  // a gap shorter than hold_s: fly on
  run.sim.AdvanceTo(1.3);
  EXPECT_EQ(run.Mode(), FlightMode::kFlying);
  EXPECT_EQ(run.Cut(), 0.0);
  run.SetLink(0.005, 100.0);
  run.sim.AdvanceTo(3.05);
  ASSERT_EQ(run.Mode(), FlightMode::kLanding);
  const Eigen::VectorXd s = run.Status();
  EXPECT_EQ(static_cast<FlightEndCause>(static_cast<int>(s[FlightSupervisor::kLandingCause])),
            FlightEndCause::kMissionEnd);
  EXPECT_NEAR(s[FlightSupervisor::kLandingStart], 3.0, 1e-9);
  const TrajectoryHandle handle = run.Handle();
  ASSERT_NE(handle.trajectory, nullptr);
  EXPECT_EQ(handle.version, 1u);
  // The descent: from the estimate straight down to touchdown_z - below_ground, at rest at both
  // ends, its speed and acceleration within the limits (sampled at 1 ms).
  const planning::Trajectory& d = *handle.trajectory;
  const FlightSupervisorParams p = Params();
  EXPECT_NEAR(d.end_time() - d.start_time(), s[FlightSupervisor::kLandingDuration], 1e-9);
  EXPECT_LT((d.Eval(3.0).position - Eigen::Vector3d(26.0, 7.5, 1.2)).norm(), 1e-9);
  EXPECT_LT((d.Eval(d.end_time()).position - Eigen::Vector3d(26.0, 7.5, p.touchdown_z_m - p.below_ground_m)).norm(),
            1e-9);
  double v_max = 0, a_max = 0, xy = 0;
  for (double t = d.start_time(); t <= d.end_time(); t += 1e-3) {
    const planning::FlatOutput f = d.Eval(t);
    v_max = std::max(v_max, f.velocity.norm());
    a_max = std::max(a_max, f.acceleration.norm());
    xy = std::max(xy, (f.position.head<2>() - Eigen::Vector2d(26.0, 7.5)).norm());
  }
  EXPECT_LE(v_max, p.descent_speed_m_s + 1e-9);
  EXPECT_GT(v_max, 0.5 * p.descent_speed_m_s);
  EXPECT_LE(a_max, p.descent_accel_m_s2 + 1e-9);
  EXPECT_LT(xy, 1e-9);
  EXPECT_NEAR(d.Eval(d.end_time()).velocity.norm(), 0.0, 1e-9);

  run.sim.AdvanceTo(5.0);  // still in the air (the estimate says 1.2 m): no cut
  EXPECT_EQ(run.Cut(), 0.0);
  run.SetEstimate(Eigen::Vector3d(26.0, 7.5, 0.10), 0.3);  // near the ground but still moving
  run.sim.AdvanceTo(5.5);
  EXPECT_EQ(run.Cut(), 0.0);
  run.SetEstimate(Eigen::Vector3d(26.0, 7.5, 0.10), -0.02);  // resting: cut after ground_settle_s
  run.sim.AdvanceTo(5.5 + p.ground_settle_s - 0.02);
  EXPECT_EQ(run.Cut(), 0.0);
  run.sim.AdvanceTo(5.5 + p.ground_settle_s + 0.02);
  EXPECT_EQ(run.Cut(), 1.0);
  ASSERT_EQ(run.cuts.size(), 1u);
  EXPECT_EQ(run.cuts[0].second, FlightEndCause::kLanded);
  EXPECT_NEAR(run.cuts[0].first, 5.5 + p.ground_settle_s, 0.015);
  run.sim.AdvanceTo(6.5);
  EXPECT_EQ(run.cuts.size(), 1u);  // once
}

TEST(FlightSupervisorTest, ALongGapLandsAndAHardLossCuts) {
  SupervisedRun run(Params());
  run.SetLink(0.005, 5.0);
  run.sim.AdvanceTo(1.0);
  run.SetLink(0.6, 5.0);  // beyond hold_s: land on the last estimate
  run.sim.AdvanceTo(1.1);
  ASSERT_EQ(run.Mode(), FlightMode::kLanding);
  EXPECT_EQ(static_cast<FlightEndCause>(static_cast<int>(run.Status()[FlightSupervisor::kLandingCause])),
            FlightEndCause::kLinkLost);
  EXPECT_NE(run.Handle().trajectory, nullptr);
  EXPECT_EQ(run.Cut(), 0.0);
  run.SetLink(2.1, 5.0);  // no frame for cut_after_s: cut in the air
  run.sim.AdvanceTo(1.2);
  EXPECT_EQ(run.Cut(), 1.0);
  ASSERT_EQ(run.cuts.size(), 1u);
  EXPECT_EQ(run.cuts[0].second, FlightEndCause::kLinkLost);
}

// An operator's request (spinner-fly's SIGINT) lands as the mission's end does, from where
// the estimate is, and is ignored before the FCU is heard (nothing flies to land).
TEST(FlightSupervisorTest, ALandRequestLandsFromTheEstimate) {
  SupervisedRun run(Params());
  run.land_requested = true;
  run.sim.AdvanceTo(0.5);
  EXPECT_EQ(run.Mode(), FlightMode::kWaiting);
  run.land_requested = false;
  run.SetLink(0.005, 5.0);
  run.sim.AdvanceTo(1.0);
  ASSERT_EQ(run.Mode(), FlightMode::kFlying);
  run.land_requested = true;
  run.sim.AdvanceTo(1.015);
  ASSERT_EQ(run.Mode(), FlightMode::kLanding);
  EXPECT_EQ(static_cast<FlightEndCause>(static_cast<int>(run.Status()[FlightSupervisor::kLandingCause])),
            FlightEndCause::kLandRequested);
  // The first update after the request: the one at t = 1.0 (AdvanceTo(1.0) stopped before it).
  EXPECT_NEAR(run.Status()[FlightSupervisor::kLandingStart], 1.0, 1e-9);
  ASSERT_NE(run.Handle().trajectory, nullptr);
  const planning::Trajectory& landing = *run.Handle().trajectory;
  const Eigen::Vector3d start = landing.Eval(landing.start_time()).position;
  EXPECT_NEAR((start - Eigen::Vector3d(26.0, 7.5, 1.2)).norm(), 0.0, 1e-9);
  const Eigen::Vector3d end = landing.Eval(landing.end_time()).position;
  EXPECT_NEAR(end.z(), 0.09 - Params().below_ground_m, 1e-9);
  EXPECT_TRUE(run.cuts.empty());
  EXPECT_STREQ(to_string(FlightEndCause::kLandRequested), "land requested");
}

TEST(FlightSupervisorTest, NoFirstFrameCutsAtTheTimeout) {
  SupervisedRun run(Params());
  run.sim.AdvanceTo(1.99);
  EXPECT_EQ(run.Cut(), 0.0);
  run.sim.AdvanceTo(2.05);
  ASSERT_EQ(run.cuts.size(), 1u);
  EXPECT_EQ(run.cuts[0].second, FlightEndCause::kNoFirstFrame);
  EXPECT_GT(run.cuts[0].first, 2.0);
  EXPECT_LE(run.cuts[0].first, 2.0 + 0.011);
}

TEST(FlightSupervisorTest, ALandingThatDoesNotTouchDownCutsAtTheTimeout) {
  FlightSupervisorParams p = Params();
  p.landing_timeout_s = 1.0;
  SupervisedRun run(p);
  run.SetLink(0.005, 5.0);
  run.sim.AdvanceTo(3.5);  // landing since 3.0; the estimate stays at 1.2 m, at rest
  EXPECT_EQ(run.Mode(), FlightMode::kLanding);
  const double end = 3.0 + run.Status()[FlightSupervisor::kLandingDuration];
  run.sim.AdvanceTo(end + 0.9);
  EXPECT_EQ(run.Cut(), 0.0);
  run.sim.AdvanceTo(end + 1.1);
  ASSERT_EQ(run.cuts.size(), 1u);
  EXPECT_EQ(run.cuts[0].second, FlightEndCause::kLandingTimeout);
  EXPECT_NEAR(run.cuts[0].first, end + 1.0, 0.015);
}

// An estimate a few centimetres off (outside ground_tolerance_m) of a vehicle at rest after the
// descent: down all the same, cut once the reference has rested below the ground for the
// settling time -- not left spinning on its feet until the timeout.
TEST(FlightSupervisorTest, AtRestNearTheGroundAfterTheDescentIsLanded) {
  const FlightSupervisorParams p = Params();
  SupervisedRun run(p);
  run.SetLink(0.005, 5.0);
  run.sim.AdvanceTo(3.05);
  const double end = 3.0 + run.Status()[FlightSupervisor::kLandingDuration];
  run.SetEstimate(Eigen::Vector3d(26.0, 7.5, p.touchdown_z_m + 0.1), 0.01);
  run.sim.AdvanceTo(end + p.ground_settle_s - 0.02);
  EXPECT_EQ(run.Cut(), 0.0);
  run.sim.AdvanceTo(end + p.ground_settle_s + 0.02);
  ASSERT_EQ(run.cuts.size(), 1u);
  EXPECT_EQ(run.cuts[0].second, FlightEndCause::kLanded);
}

TEST(FlightSupervisorTest, ANonFiniteEstimateCuts) {
  SupervisedRun run(Params());
  run.SetLink(0.005, 5.0);
  run.sim.AdvanceTo(0.5);
  run.SetEstimate(Eigen::Vector3d(26.0, std::nan(""), 1.2), 0.0);
  run.sim.AdvanceTo(0.6);
  ASSERT_EQ(run.cuts.size(), 1u);
  EXPECT_EQ(run.cuts[0].second, FlightEndCause::kBadEstimate);
}

TEST(FlightSupervisorTest, ValidateNamesTheField) {
  FlightSupervisorParams p;
  p.hold_s = 3.0;
  EXPECT_MESSAGE(p.Validate(), "hold_s", "cut_after_s");
  p = {};
  p.rate_hz = 0.0;
  EXPECT_MESSAGE(FlightSupervisor{p}, "rate_hz");
  p = {};
  p.touchdown_z_m = kInf;
  EXPECT_MESSAGE(p.Validate(), "touchdown_z_m");
  p = {};
  p.below_ground_m = -0.1;
  EXPECT_MESSAGE(p.Validate(), "below_ground_m");
  p = {};
  p.landing_timeout_s = 0.2;
  EXPECT_MESSAGE(p.Validate(), "ground_settle_s", "landing_timeout_s");
  EXPECT_STREQ(to_string(FlightEndCause::kLinkLost), "link lost");
}

}  // namespace
}  // namespace spinner::systems::hardware
