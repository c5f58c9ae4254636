#include "spinner/vehicle/body_state.h"

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace spinner::vehicle {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;

TEST(BodyStateTest, TheLayoutIsContiguousInThePaperOrder) {
  EXPECT_EQ(BodyState::kPosition, 0);
  EXPECT_EQ(BodyState::kQuaternion, BodyState::kPosition + 3);
  EXPECT_EQ(BodyState::kVelocity, BodyState::kQuaternion + 4);
  EXPECT_EQ(BodyState::kAngularVelocity, BodyState::kVelocity + 3);
  EXPECT_EQ(BodyState::kSize, BodyState::kAngularVelocity + 3);
  EXPECT_EQ(BodyState::kSize, 13);
}

TEST(BodyStateTest, AccessorsReadAndWriteTheirSegments) {
  Eigen::VectorXd x(BodyState::kSize);
  for (int i = 0; i < BodyState::kSize; ++i) x[i] = 100.0 + i;
  EXPECT_EQ(Vector3d(BodyState::Position(x)), Vector3d(100, 101, 102));
  EXPECT_EQ(Eigen::Vector4d(BodyState::QuaternionCoeffs(x)), Eigen::Vector4d(103, 104, 105, 106));
  EXPECT_EQ(Vector3d(BodyState::Velocity(x)), Vector3d(107, 108, 109));
  EXPECT_EQ(Vector3d(BodyState::AngularVelocity(x)), Vector3d(110, 111, 112));
  // w first: Eigen's (w, x, y, z) constructor, not its x, y, z, w storage.
  const Quaterniond q = BodyState::Attitude(x);
  EXPECT_EQ(q.w(), 103.0);
  EXPECT_EQ(q.z(), 106.0);

  BodyState::Velocity(x) = Vector3d(-1, -2, -3);
  BodyState::SetAttitude(x, Quaterniond(0.5, -0.5, 0.5, -0.5));
  EXPECT_EQ(x[7], -1.0);
  EXPECT_EQ(x[9], -3.0);
  EXPECT_EQ(x[3], 0.5);
  EXPECT_EQ(x[4], -0.5);
  EXPECT_EQ(x[6], -0.5);
  EXPECT_EQ(x[10], 110.0);  // the neighbours untouched
}

TEST(BodyStateTest, WorksOnASegmentOfALongerVectorAndOnOtherScalars) {
  Eigen::VectorXd log = Eigen::VectorXd::Zero(2 + BodyState::kSize + 3);
  auto x = log.segment<BodyState::kSize>(2);
  BodyState::AngularVelocity(x).z() = 9.3;
  EXPECT_EQ(log[2 + 12], 9.3);

  Eigen::Matrix<float, BodyState::kSize, 1> xf = Eigen::Matrix<float, BodyState::kSize, 1>::Zero();
  BodyState::SetAttitude(xf, Eigen::Quaternionf::Identity());
  EXPECT_EQ(BodyState::Attitude(xf).w(), 1.0f);
}

TEST(BodyStateTest, TheValueFormRoundTrips) {
  BodyState s;
  s.p_W = Vector3d(1, 2, 3);
  s.q_WB = Quaterniond(Eigen::AngleAxisd(0.7, Vector3d(0.2, 0.3, 1).normalized()));
  s.v_W = Vector3d(-1, 0.5, 0.25);
  s.w_B = Vector3d(0.1, -0.2, 9.3);
  const BodyState::Vector<double> x = s.ToVector();
  const BodyState back = BodyState::FromVector(x);
  EXPECT_EQ(back.p_W, s.p_W);
  EXPECT_EQ(back.q_WB.coeffs(), s.q_WB.coeffs());
  EXPECT_EQ(back.v_W, s.v_W);
  EXPECT_EQ(back.w_B, s.w_B);
  // The default is at rest at the origin, level.
  const BodyState::Vector<double> rest = BodyState{}.ToVector();
  EXPECT_EQ(rest[BodyState::kQuaternion], 1.0);
  EXPECT_EQ(rest.norm(), 1.0);
}

}  // namespace
}  // namespace spinner::vehicle
