// Trapezoidal time allocation against its closed forms, and the limit claims of its header
// checked on single rest-to-rest MINCO pieces.
#include "spinner/optimization/time_allocation.h"

#include <cmath>

#include <gtest/gtest.h>

#include "spinner/optimization/minco.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::optimization {
namespace {

TEST(TimeAllocationTest, TrapezoidAndTriangleClosedForms) {
  // v = 2, a = 1: the profile reaches v_max iff L >= v^2 / a = 4.
  EXPECT_DOUBLE_EQ(TrapezoidalDuration(9.0, 2.0, 1.0), 9.0 / 2.0 + 2.0);  // trapezoid
  EXPECT_DOUBLE_EQ(TrapezoidalDuration(1.0, 2.0, 1.0), 2.0);              // triangle 2 sqrt(L/a)
  EXPECT_DOUBLE_EQ(TrapezoidalDuration(4.0, 2.0, 1.0), 4.0);              // the two meet
  EXPECT_NEAR(TrapezoidalDuration(4.0 - 1e-12, 2.0, 1.0), 4.0, 1e-11);
  EXPECT_DOUBLE_EQ(TrapezoidalDuration(0.0, 2.0, 1.0), 0.0);
  // Triangle: peak speed sqrt(L a) < v_max, and the time is twice the time to reach it.
  const double l = 0.5, a = 3.0;
  EXPECT_DOUBLE_EQ(TrapezoidalDuration(l, 5.0, a), 2.0 * std::sqrt(l * a) / a);
}

TEST(TimeAllocationTest, WaypointsGiveOneDurationPerPiece) {
  Eigen::Matrix3Xd w(3, 4);
  w.col(0) << 0.0, 0.0, 0.0;
  w.col(1) << 3.0, 4.0, 0.0;   // L = 5: trapezoid
  w.col(2) << 3.0, 4.0, 1.0;   // L = 1: triangle
  w.col(3) << 3.0, 4.0, 1.25;  // L = 0.25: triangle
  TrapezoidalTimeAllocationOptions options;
  options.max_velocity_m_s = 2.0;
  options.max_acceleration_m_s2 = 1.5;  // v^2 / a = 2.667
  options.time_scale = 1.2;
  const Eigen::VectorXd t = TrapezoidalTimeAllocation(w, options);
  ASSERT_EQ(t.size(), 3);
  EXPECT_DOUBLE_EQ(t[0], 1.2 * (5.0 / 2.0 + 2.0 / 1.5));
  EXPECT_DOUBLE_EQ(t[1], 1.2 * 2.0 * std::sqrt(1.0 / 1.5));
  EXPECT_DOUBLE_EQ(t[2], 1.2 * 2.0 * std::sqrt(0.25 / 1.5));
}

TEST(TimeAllocationTest, DocumentedScaleKeepsARestToRestPieceWithinLimits) {
  // time_scale 1.875 (jerk) / 2.1875 (snap) keeps one rest-to-rest piece under both limits,
  // and time_scale 1 does not (file comment of time_allocation.h).
  for (int s : {3, 4}) {
    for (double length : {0.3, 1.0, 12.0}) {
      for (double scale : {1.0, s == 3 ? 1.875 : 2.1875}) {
        Eigen::Matrix3Xd w = Eigen::Matrix3Xd::Zero(3, 2);
        w(0, 1) = length;
        TrapezoidalTimeAllocationOptions options;
        options.max_velocity_m_s = 2.0;
        options.max_acceleration_m_s2 = 2.0;
        options.time_scale = scale;
        const Eigen::VectorXd t = TrapezoidalTimeAllocation(w, options);
        Minco minco(s, 1);
        Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, s), tail = head;
        tail.col(0) = w.col(1);
        minco.Generate(head, tail, Eigen::Matrix3Xd(3, 0), t);
        double v_peak = 0.0, a_peak = 0.0;
        for (int k = 0; k <= 2000; ++k) {
          v_peak = std::max(v_peak, minco.Eval(t[0] * k / 2000.0, 1).norm());
          a_peak = std::max(a_peak, minco.Eval(t[0] * k / 2000.0, 2).norm());
        }
        if (scale > 1.0) {
          EXPECT_LE(v_peak, 2.0 + 1e-12) << "s " << s << " L " << length;
          EXPECT_LE(a_peak, 2.0 + 1e-12) << "s " << s << " L " << length;
        } else {
          EXPECT_GT(std::max(v_peak, a_peak), 2.0) << "s " << s << " L " << length;
        }
      }
    }
  }
}

TEST(TimeAllocationTest, BadInputsAreNamed) {
  TrapezoidalTimeAllocationOptions options;
  const Eigen::Matrix3Xd w = Eigen::Matrix3Xd::Random(3, 3);
  options.max_velocity_m_s = 0.0;
  EXPECT_MESSAGE(TrapezoidalTimeAllocation(w, options), "max_velocity_m_s is 0");
  options = {};
  options.max_acceleration_m_s2 = -1.0;
  EXPECT_MESSAGE(TrapezoidalTimeAllocation(w, options), "max_acceleration_m_s2 is -1");
  options = {};
  options.time_scale = std::nan("");
  EXPECT_MESSAGE(TrapezoidalTimeAllocation(w, options), "time_scale is nan");
  options = {};
  EXPECT_MESSAGE(TrapezoidalTimeAllocation(w.leftCols(1), options), "waypoints has 1 columns",
                 ">= 2");
  Eigen::Matrix3Xd bad = w;
  bad(2, 2) = INFINITY;
  EXPECT_MESSAGE(TrapezoidalTimeAllocation(bad, options), "waypoint 2 is not finite");
  bad = w;
  bad.col(2) = bad.col(1);
  EXPECT_MESSAGE(TrapezoidalTimeAllocation(bad, options), "waypoints 1 and 2 coincide");
  EXPECT_MESSAGE(TrapezoidalDuration(-1.0, 1.0, 1.0), "length_m is -1");
  EXPECT_MESSAGE(TrapezoidalDuration(1.0, 1.0, 0.0), "max_acceleration_m_s2 is 0");
}

}  // namespace
}  // namespace spinner::optimization
