// SplicedTrajectory: each segment in its interval, pruning that keeps a long flight's chain
// short, and a C3 splice when the next trajectory starts from the committed one's head.
#include "spinner/systems/planning/spliced_trajectory.h"

#include <cmath>

#include <gtest/gtest.h>

#include "spinner/optimization/minco.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/planning/minco_trajectory.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::planning {
namespace {

std::shared_ptr<const Trajectory> Hover(const Eigen::Vector3d& p) { return std::make_shared<HoverTrajectory>(p); }

// A minimum-snap piece from `from`'s state at t0 to rest at `to` over T.
std::shared_ptr<const Trajectory> From(const Trajectory& from, double t0, const Eigen::Vector3d& to, double T) {
  const FlatOutput f = from.Eval(t0);
  Eigen::Matrix3Xd head(3, 4), tail = Eigen::Matrix3Xd::Zero(3, 4);
  head << f.position, f.velocity, f.acceleration, f.jerk;
  tail.col(0) = to;
  optimization::Minco m(4, 1);
  m.Generate(head, tail, Eigen::Matrix3Xd::Zero(3, 0), Eigen::VectorXd::Constant(1, T));
  return std::make_shared<MincoTrajectory>(m, t0);
}

TEST(SplicedTrajectoryTest, EachSegmentInItsInterval) {
  const auto a = Hover(Eigen::Vector3d(1, 2, 3));
  const auto b = Hover(Eigen::Vector3d(4, 5, 6));
  const auto s = SplicedTrajectory::Splice(a, b, 2.0, 1.0);
  EXPECT_EQ(s->num_segments(), 2);
  EXPECT_EQ(s->Eval(1.999).position, Eigen::Vector3d(1, 2, 3));
  EXPECT_EQ(s->Eval(2.0).position, Eigen::Vector3d(4, 5, 6));
  EXPECT_EQ(s->Eval(-100.0).position, Eigen::Vector3d(1, 2, 3));
  EXPECT_MESSAGE(s->Eval(NAN), "NaN");
}

TEST(SplicedTrajectoryTest, ContinuousToJerkAtASpliceFromTheHead) {
  std::shared_ptr<const Trajectory> committed = From(HoverTrajectory(Eigen::Vector3d::Zero()), 0.0,
                                                     Eigen::Vector3d(6, 0, 1), 5.0);
  // Replan every 0.1 s towards a goal that moves, as a receding-horizon planner does.
  for (int i = 1; i <= 300; ++i) {
    const double ts = 0.1 * i + 0.05, now = 0.1 * i;
    const auto next = From(*committed, ts, Eigen::Vector3d(6 + 0.02 * i, 0.5 * std::sin(0.1 * i), 1), 5.0);
    const auto spliced = SplicedTrajectory::Splice(committed, next, ts, now);
    const FlatOutput before = committed->Eval(ts), after = spliced->Eval(ts);
    EXPECT_LT((before.position - after.position).norm(), 1e-9);
    EXPECT_LT((before.velocity - after.velocity).norm(), 1e-9);
    EXPECT_LT((before.acceleration - after.acceleration).norm(), 1e-9);
    EXPECT_LT((before.jerk - after.jerk).norm(), 1e-8);
    // Pruned: the segment in use now, and the new one.
    EXPECT_LE(spliced->num_segments(), 3) << "after " << i << " splices";
    committed = spliced;
  }
}

TEST(SplicedTrajectoryTest, RejectsBadSplices) {
  const auto a = Hover(Eigen::Vector3d::Zero());
  const auto s = SplicedTrajectory::Splice(a, a, 2.0, 1.0);
  EXPECT_MESSAGE(SplicedTrajectory::Splice(s, a, 1.5, 1.0), "not after the last splice");
  EXPECT_MESSAGE(SplicedTrajectory::Splice(s, a, 3.0, 3.5), "keep_from_s <= splice_time_s");
  EXPECT_MESSAGE(SplicedTrajectory::Splice(s, nullptr, 3.0, 2.5), "must not be null");
}

}  // namespace
}  // namespace spinner::systems::planning
