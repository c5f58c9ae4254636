// Lemniscate: the paper's extents and peak speed, derivatives against finite differences,
// continuity at the ramp joints, rest and hold at both ends, parameter errors. Also
// HoverTrajectory.
#include "spinner/systems/planning/lemniscate.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/systems/planning/hover_trajectory.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::planning {
namespace {

constexpr double kPi = 3.14159265358979323846;

// Every derivative of `out`, as an array: 0 = position .. 4 = snap.
std::vector<Eigen::Vector3d> Derivatives(const FlatOutput& out) {
  return {out.position, out.velocity, out.acceleration, out.jerk, out.snap};
}

TEST(LemniscateTest, DefaultsAreThePapers) {
  const Lemniscate lem;
  const LemniscateParams& p = lem.params();
  EXPECT_EQ(p.extents_m, Eigen::Vector3d(6.0, 3.0, 0.6));
  EXPECT_EQ(p.centre_m, Eigen::Vector3d(0.0, 0.0, 1.2));
  EXPECT_EQ(p.peak_speed_m_s, 2.0);
  EXPECT_EQ(p.laps, 2);
  // Omega = 2 / sqrt(3^2 + 0.3^2 + 4 1.5^2).
  EXPECT_NEAR(lem.angular_rate_rad_s(), 2.0 / std::sqrt(18.09), 1e-15);
  EXPECT_NEAR(lem.lap_period_s(), 2.0 * kPi / lem.angular_rate_rad_s(), 1e-12);
  // Timing: [t0, t1] ramp, [t1, t2] constant rate, [t2, t3] ramp; 2 pi laps of phase.
  const double w = lem.angular_rate_rad_s(), tr = p.ramp_time_s;
  EXPECT_DOUBLE_EQ(lem.constant_rate_start_time_s(), p.start_time_s + tr);
  EXPECT_NEAR(lem.constant_rate_end_time_s() - lem.constant_rate_start_time_s(), (4.0 * kPi - w * tr) / w, 1e-12);
  EXPECT_NEAR(lem.end_time(), lem.constant_rate_end_time_s() + tr, 1e-12);
  EXPECT_NEAR(lem.EvalPhase(lem.constant_rate_start_time_s()).theta, 0.5 * w * tr, 1e-12);
  EXPECT_NEAR(lem.EvalPhase(lem.end_time()).theta, 4.0 * kPi, 1e-12);
  EXPECT_NEAR(lem.EvalPhase(lem.end_time() - 1e-9).theta, 4.0 * kPi, 1e-9);
}

TEST(LemniscateTest, ExtentsAreExactlyThePapers) {
  LemniscateParams p;
  p.start_time_s = 1.5;
  const Lemniscate lem(p);
  // At the extreme phases, exactly.
  const Eigen::Vector3d c = p.centre_m;
  EXPECT_NEAR(lem.PositionAtPhase(kPi / 2).x() - c.x(), 3.0, 1e-15);
  EXPECT_NEAR(lem.PositionAtPhase(3 * kPi / 2).x() - c.x(), -3.0, 1e-15);
  EXPECT_NEAR(lem.PositionAtPhase(kPi / 4).y() - c.y(), 1.5, 1e-15);
  EXPECT_NEAR(lem.PositionAtPhase(3 * kPi / 4).y() - c.y(), -1.5, 1e-15);
  EXPECT_NEAR(lem.PositionAtPhase(kPi / 2).z() - c.z(), 0.3, 1e-15);
  EXPECT_NEAR(lem.PositionAtPhase(3 * kPi / 2).z() - c.z(), -0.3, 1e-15);
  // Along the flown trajectory (1 ms samples): the box is [c - L/2, c + L/2], reached.
  Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e9), hi = -lo;
  for (double t = lem.start_time() - 1.0; t <= lem.end_time() + 1.0; t += 1e-3) {
    const Eigen::Vector3d x = lem.Eval(t).position;
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  const Eigen::Vector3d span = hi - lo;
  EXPECT_NEAR(span.x(), 6.0, 1e-6);
  EXPECT_NEAR(span.y(), 3.0, 1e-6);
  EXPECT_NEAR(span.z(), 0.6, 1e-6);
  EXPECT_LE(hi.x(), c.x() + 3.0 + 1e-14);
  EXPECT_GE(lo.x(), c.x() - 3.0 - 1e-14);
  EXPECT_LE(hi.y(), c.y() + 1.5 + 1e-14);
  EXPECT_GE(lo.y(), c.y() - 1.5 - 1e-14);
  EXPECT_LE(hi.z(), c.z() + 0.3 + 1e-14);
  EXPECT_GE(lo.z(), c.z() - 0.3 - 1e-14);
  EXPECT_NEAR(0.5 * (hi + lo).x(), c.x(), 1e-6);
  EXPECT_NEAR(0.5 * (hi + lo).y(), c.y(), 1e-6);
  EXPECT_NEAR(0.5 * (hi + lo).z(), c.z(), 1e-6);
}

// max over theta of |dp/dtheta| by a dense scan refined by golden section, to 1e-10.
double NumericalMaxPathSpeed(const Lemniscate& lem) {
  auto speed = [&](double th) {
    const double h = 1e-5;  // |dp/dtheta| from the closed-form position, central difference
    return ((lem.PositionAtPhase(th + h) - lem.PositionAtPhase(th - h)) / (2 * h)).norm();
  };
  auto analytic = [&](double th) {
    const Eigen::Vector3d half = 0.5 * lem.params().extents_m;
    return Eigen::Vector3d(half.x() * std::cos(th), 2 * half.y() * std::cos(2 * th), half.z() * std::cos(th)).norm();
  };
  EXPECT_NEAR(speed(0.3), analytic(0.3), 1e-8);
  const int n = 20000;
  int best = 0;
  for (int i = 0; i < n; ++i)
    if (analytic(2 * kPi * i / n) > analytic(2 * kPi * best / n)) best = i;
  double a = 2 * kPi * (best - 1) / n, b = 2 * kPi * (best + 1) / n;
  const double g = 0.5 * (std::sqrt(5.0) - 1.0);
  while (b - a > 1e-10) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if (analytic(x1) > analytic(x2)) b = x2; else a = x1;
  }
  return analytic(0.5 * (a + b));
}

TEST(LemniscateTest, MaximumPathSpeedIsTheClosedForm) {
  for (const Eigen::Vector3d& extents :
       {Eigen::Vector3d(6.0, 3.0, 0.6), Eigen::Vector3d(1.0, 4.0, 0.0), Eigen::Vector3d(0.0, 0.0, 2.0),
        Eigen::Vector3d(3.0, 0.5, 1.0)}) {
    LemniscateParams p;
    p.extents_m = extents;
    const Lemniscate lem(p);
    EXPECT_NEAR(NumericalMaxPathSpeed(lem), lem.max_path_speed_m_per_rad(), 1e-10) << extents.transpose();
  }
}

TEST(LemniscateTest, PeakSpeedIsExactAndNeverExceeded) {
  for (double peak : {2.0, 0.7}) {
    LemniscateParams p;
    p.peak_speed_m_s = peak;
    const Lemniscate lem(p);
    double max_all = 0, max_const = 0;
    for (double t = lem.start_time() - 1.0; t <= lem.end_time() + 1.0; t += 1e-3) {
      const double s = lem.Eval(t).velocity.norm();
      max_all = std::max(max_all, s);
      if (t >= lem.constant_rate_start_time_s() && t <= lem.constant_rate_end_time_s())
        max_const = std::max(max_const, s);
    }
    EXPECT_LE(max_all, peak * (1 + 1e-14));
    EXPECT_NEAR(max_const, peak, 1e-6);
    // At the centre crossing theta = pi (inside [t1, t2] with the defaults): exactly.
    const double t_pi = lem.constant_rate_start_time_s() +
                        (kPi - 0.5 * lem.angular_rate_rad_s() * p.ramp_time_s) / lem.angular_rate_rad_s();
    EXPECT_NEAR(lem.Eval(t_pi).velocity.norm(), peak, 1e-12);
    EXPECT_LT((lem.Eval(t_pi).position - p.centre_m).norm(), 1e-12);
  }
}

// Central differences of each derivative against the next, at times spread over the ramps and
// the constant part (away from the joints, where crackle jumps).
TEST(LemniscateTest, DerivativesMatchFiniteDifferences) {
  const Lemniscate lem;
  const double t1 = lem.constant_rate_start_time_s(), t2 = lem.constant_rate_end_time_s();
  std::vector<double> times;
  for (double f : {0.05, 0.21, 0.5, 0.77, 0.93}) {
    times.push_back(lem.start_time() + f * (t1 - lem.start_time()));
    times.push_back(t1 + f * (t2 - t1));
    times.push_back(t2 + f * (lem.end_time() - t2));
  }
  const double h = 1e-4;
  for (double t : times) {
    const auto d = Derivatives(lem.Eval(t));
    const auto dp = Derivatives(lem.Eval(t + h));
    const auto dm = Derivatives(lem.Eval(t - h));
    for (int i = 0; i < 4; ++i) {
      const Eigen::Vector3d fd = (dp[i] - dm[i]) / (2 * h);
      EXPECT_LT((fd - d[i + 1]).norm(), 1e-6 * (1 + d[i + 1].norm())) << "derivative " << i + 1 << " at t = " << t;
    }
  }
}

TEST(LemniscateTest, ContinuousAtTheRampJoints) {
  const Lemniscate lem;
  const double e = 1e-9;
  for (double tj : {lem.start_time(), lem.constant_rate_start_time_s(), lem.constant_rate_end_time_s(), lem.end_time()}) {
    const auto before = Derivatives(lem.Eval(tj - e));
    const auto at = Derivatives(lem.Eval(tj));
    const auto after = Derivatives(lem.Eval(tj + e));
    for (int i = 0; i < 5; ++i) {
      EXPECT_LT((before[i] - at[i]).norm(), 1e-7) << "derivative " << i << " at joint " << tj;
      EXPECT_LT((after[i] - at[i]).norm(), 1e-7) << "derivative " << i << " at joint " << tj;
    }
  }
  // The constant part really has the constant rate, and the ramps none of it at their ends.
  EXPECT_DOUBLE_EQ(lem.EvalPhase(lem.constant_rate_start_time_s()).w1, lem.angular_rate_rad_s());
  EXPECT_EQ(lem.EvalPhase(lem.constant_rate_start_time_s()).w2, 0.0);
}

TEST(LemniscateTest, RestsAtTheCentreAndHoldsOutside) {
  LemniscateParams p;
  p.start_time_s = 2.0;
  p.centre_m = Eigen::Vector3d(1.0, -2.0, 1.5);
  const Lemniscate lem(p);
  for (double t : {-100.0, 0.0, 2.0, lem.end_time(), lem.end_time() + 0.1, 1e6}) {
    const auto d = Derivatives(lem.Eval(t));
    EXPECT_EQ(d[0], p.centre_m) << "t = " << t;
    for (int i = 1; i < 5; ++i) EXPECT_EQ(d[i], Eigen::Vector3d::Zero()) << "derivative " << i << " t = " << t;
  }
  // Next to the ends: still (almost) there.
  EXPECT_LT((lem.Eval(2.0 + 1e-3).position - p.centre_m).norm(), 1e-12);
  EXPECT_LT((lem.Eval(lem.end_time() - 1e-3).position - p.centre_m).norm(), 1e-12);
  EXPECT_LT(lem.Eval(lem.end_time() - 1e-3).velocity.norm(), 1e-10);
  EXPECT_THROW(lem.Eval(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
}

TEST(LemniscateTest, BadParamsAreNamed) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto with = [](auto edit) {
    LemniscateParams p;
    edit(p);
    return p;
  };
  EXPECT_MESSAGE(Lemniscate(with([&](auto& p) { p.centre_m.x() = nan; })), "LemniscateParams: centre_m");
  EXPECT_MESSAGE(Lemniscate(with([](auto& p) { p.extents_m.y() = -1; })), "extents_m", ">= 0", "-1");
  EXPECT_MESSAGE(Lemniscate(with([](auto& p) { p.extents_m.setZero(); })), "extents_m", "one positive");
  EXPECT_MESSAGE(Lemniscate(with([](auto& p) { p.peak_speed_m_s = 0; })), "peak_speed_m_s", "positive");
  EXPECT_MESSAGE(Lemniscate(with([](auto& p) { p.laps = 0; })), "laps", ">= 1", "got 0");
  EXPECT_MESSAGE(Lemniscate(with([](auto& p) { p.ramp_time_s = -1; })), "ramp_time_s", "positive");
  EXPECT_MESSAGE(Lemniscate(with([](auto& p) { p.ramp_time_s = 30; p.laps = 1; })), "ramp_time_s",
                 "lap period", "got 30");
  EXPECT_MESSAGE(Lemniscate(with([&](auto& p) { p.start_time_s = nan; })), "start_time_s", "finite");
}

TEST(HoverTrajectoryTest, FixedPointAtAnyTime) {
  const HoverTrajectory hover(Eigen::Vector3d(0.5, -1.0, 1.2));
  for (double t : {-10.0, 0.0, 3.7, 1e9}) {
    const auto d = Derivatives(hover.Eval(t));
    EXPECT_EQ(d[0], Eigen::Vector3d(0.5, -1.0, 1.2));
    for (int i = 1; i < 5; ++i) EXPECT_EQ(d[i], Eigen::Vector3d::Zero());
  }
  EXPECT_EQ(hover.start_time(), 0.0);
  EXPECT_EQ(hover.end_time(), 0.0);
  EXPECT_THROW(hover.Eval(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  EXPECT_MESSAGE(HoverTrajectory(Eigen::Vector3d(0, std::numeric_limits<double>::infinity(), 0)),
                 "HoverTrajectory: position_m must be finite");
}

}  // namespace
}  // namespace spinner::systems::planning
