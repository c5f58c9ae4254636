#include "spinner/systems/controllers/attitude_error.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include <Eigen/Geometry>
#include <unsupported/Eigen/AutoDiff>

namespace spinner::systems {
namespace {

using Q4 = Quaternion4<double>;

constexpr double kPi = 3.14159265358979323846;

Q4 FromEigen(const Eigen::Quaterniond& q) { return Q4(q.w(), q.x(), q.y(), q.z()); }
Eigen::Quaterniond ToEigen(const Q4& q) { return Eigen::Quaterniond(q[0], q[1], q[2], q[3]); }

// A uniformly random unit quaternion (normalized 4-D Gaussian), either sign.
Q4 RandomUnit(std::mt19937* gen) {
  std::normal_distribution<double> n(0.0, 1.0);
  Q4 q(n(*gen), n(*gen), n(*gen), n(*gen));
  return q / q.norm();
}

Q4 Rz(double angle) { return Q4(std::cos(0.5 * angle), 0.0, 0.0, std::sin(0.5 * angle)); }

Eigen::Vector3d BodyZ(const Q4& q) { return ToEigen(q).toRotationMatrix().col(2); }

TEST(AttitudeErrorTest, QuaternionProductMatchesEigen) {
  std::mt19937 gen(1);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int i = 0; i < 200; ++i) {
    // Not only unit quaternions: the product is bilinear.
    const Q4 a(n(gen), n(gen), n(gen), n(gen)), b(n(gen), n(gen), n(gen), n(gen));
    const Q4 c = QuaternionProduct<double>(a, b);
    const Q4 expected = FromEigen(ToEigen(a) * ToEigen(b));
    EXPECT_LT((c - expected).cwiseAbs().maxCoeff(), 1e-14) << "sample " << i;
    const Q4 conj = QuaternionConjugate<double>(a);
    EXPECT_EQ(conj, FromEigen(ToEigen(a).conjugate()));
  }
  // And BodyAttitudeError is q^-1 (x) q_ref: q (x) q_e == q_ref.
  for (int i = 0; i < 100; ++i) {
    const Q4 q = RandomUnit(&gen), q_ref = RandomUnit(&gen);
    const Q4 q_e = BodyAttitudeError<double>(q, q_ref);
    EXPECT_LT((QuaternionProduct<double>(q, q_e) - q_ref).cwiseAbs().maxCoeff(), 1e-14);
  }
}

TEST(AttitudeErrorTest, SplitRecomposesWithZeroTiltZAndZeroYawXY) {
  std::mt19937 gen(2);
  for (int i = 0; i < 1000; ++i) {
    const Q4 q_e = RandomUnit(&gen);
    const TiltYaw<double> s = SplitTiltYaw<double>(q_e);
    EXPECT_EQ(s.tilt[3], 0.0) << "sample " << i;
    EXPECT_EQ(s.yaw[1], 0.0) << "sample " << i;
    EXPECT_EQ(s.yaw[2], 0.0) << "sample " << i;
    EXPECT_NEAR(s.tilt.norm(), 1.0, 1e-14);
    EXPECT_NEAR(s.yaw.norm(), 1.0, 1e-14);
    EXPECT_GE(s.tilt[0], 0.0);  // n >= 0: the short way
    EXPECT_LT((QuaternionProduct<double>(s.tilt, s.yaw) - q_e).cwiseAbs().maxCoeff(), 1e-14)
        << "sample " << i;
  }
}

TEST(AttitudeErrorTest, PureBodyYawErrorHasIdentityTilt) {
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> angle(-kPi, kPi);
  for (int i = 0; i < 500; ++i) {
    const Q4 q = RandomUnit(&gen);
    const double a = angle(gen);
    for (double sign : {1.0, -1.0}) {  // q_ref and -q_ref are the same attitude
      const Q4 q_ref = sign * QuaternionProduct<double>(q, Rz(a));
      const TiltYaw<double> s = SplitTiltYaw<double>(BodyAttitudeError<double>(q, q_ref));
      EXPECT_LT((s.tilt - Q4(1.0, 0.0, 0.0, 0.0)).cwiseAbs().maxCoeff(), 1e-14)
          << "sample " << i << " yaw " << a;
      // The yaw part is that yaw, up to the sign of the quaternion.
      EXPECT_LT((s.yaw - sign * Rz(a)).cwiseAbs().maxCoeff(), 1e-14);
    }
  }
}

TEST(AttitudeErrorTest, TiltIsInvariantToTheSignOfTheError) {
  std::mt19937 gen(4);
  for (int i = 0; i < 500; ++i) {
    const Q4 q_e = RandomUnit(&gen);
    const TiltYaw<double> a = SplitTiltYaw<double>(q_e);
    const TiltYaw<double> b = SplitTiltYaw<double>(Q4(-q_e));
    EXPECT_LT((a.tilt - b.tilt).cwiseAbs().maxCoeff(), 1e-15) << "sample " << i;
    EXPECT_LT((a.yaw + b.yaw).cwiseAbs().maxCoeff(), 1e-15) << "sample " << i;
  }
}

TEST(AttitudeErrorTest, TiltAngleIsTheAngleBetweenTheBodyZAxes) {
  std::mt19937 gen(5);
  for (int i = 0; i < 1000; ++i) {
    const Q4 q = RandomUnit(&gen), q_ref = RandomUnit(&gen);
    const TiltYaw<double> s = SplitTiltYaw<double>(BodyAttitudeError<double>(q, q_ref));
    const double dot = BodyZ(q).dot(BodyZ(q_ref));
    // cos(2 acos(w)) = 2 w^2 - 1, exact in floating point away from acos' ill conditioning.
    EXPECT_NEAR(2.0 * s.tilt[0] * s.tilt[0] - 1.0, dot, 1e-13) << "sample " << i;
    if (std::abs(dot) < 0.99) {
      EXPECT_NEAR(2.0 * std::acos(s.tilt[0]), std::acos(dot), 1e-12) << "sample " << i;
    }
    // And the tilt alone moves z_b onto z_b,ref: R(q) R(q_xy) e_z == z_b,ref.
    const Eigen::Vector3d z = ToEigen(q).toRotationMatrix() * BodyZ(s.tilt);
    EXPECT_LT((z - BodyZ(q_ref)).cwiseAbs().maxCoeff(), 1e-13) << "sample " << i;
  }
}

TEST(AttitudeErrorTest, HalfTurnTiltIsFiniteAndRecomposes) {
  for (double b : {0.0, 0.3, 1.2, kPi / 2, 2.5}) {
    // A 180-degree tilt about the horizontal axis (cos b, sin b, 0): w = z = 0.
    const Q4 q_e(0.0, std::cos(b), std::sin(b), 0.0);
    const TiltYaw<double> s = SplitTiltYaw<double>(q_e);
    EXPECT_TRUE(s.tilt.allFinite()) << "b " << b;
    EXPECT_TRUE(s.yaw.allFinite()) << "b " << b;
    EXPECT_LT((QuaternionProduct<double>(s.tilt, s.yaw) - q_e).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_EQ(s.tilt[3], 0.0);
    EXPECT_EQ(s.yaw, Q4(1.0, 0.0, 0.0, 0.0));
    // From two attitudes whose z axes are opposite.
    const Q4 q(1.0, 0.0, 0.0, 0.0);
    const Q4 q_ref = QuaternionProduct<double>(q_e, Rz(0.7));
    const TiltYaw<double> s2 = SplitTiltYaw<double>(BodyAttitudeError<double>(q, q_ref));
    EXPECT_TRUE(s2.tilt.allFinite() && s2.yaw.allFinite());
    EXPECT_LT((QuaternionProduct<double>(s2.tilt, s2.yaw) - q_ref).cwiseAbs().maxCoeff(), 1e-14);
    EXPECT_NEAR(BodyZ(q_ref).z(), -1.0, 1e-15);
  }
  // Just short of the switch, and with AutoDiff scalars at it: still finite.
  const Q4 near(1e-13, std::sqrt(1.0 - 2e-26), 0.0, 1e-13);
  const TiltYaw<double> s = SplitTiltYaw<double>(near);
  EXPECT_TRUE(s.tilt.allFinite() && s.yaw.allFinite());
  EXPECT_LT((QuaternionProduct<double>(s.tilt, s.yaw) - near).cwiseAbs().maxCoeff(), 1e-12);
  using AD = Eigen::AutoDiffScalar<Eigen::Vector4d>;
  Quaternion4<AD> qa;
  for (int i = 0; i < 4; ++i) qa[i] = AD(Q4(0.0, 1.0, 0.0, 0.0)[i], 4, i);
  const TiltYaw<AD> sa = SplitTiltYaw<AD>(qa);
  for (int i = 0; i < 4; ++i) {
    EXPECT_TRUE(std::isfinite(sa.tilt[i].value()));
    EXPECT_TRUE(sa.tilt[i].derivatives().allFinite());
  }
}

}  // namespace
}  // namespace spinner::systems
