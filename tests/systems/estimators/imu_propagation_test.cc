// IMU propagation: a noise-free IMU on a closed-form spinning, translating
// trajectory reproduces the truth; F_x and F_w against finite differences of
// Propagate on the error state; biases removed; bad input named; the
// integrator's buffer and covariance.
#include "spinner/systems/estimators/imu_propagation.h"

#include <cmath>
#include <cstdio>
#include <limits>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::estimators {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// Constant spin at 9.3 rad/s about an axis tilted 15 deg from z_I, plus a
/// smooth translation of ~0.5 m at 0.5 Hz; the IMU's frame is the body's.
struct Trajectory {
  Eigen::Vector3d w_I = 9.3 * Eigen::Vector3d(std::sin(15 * kPi / 180), 0.0, std::cos(15 * kPi / 180));
  Eigen::Quaterniond q0 = Eigen::Quaterniond(Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()));
  Eigen::Vector3d g_W = Eigen::Vector3d(0, 0, -9.81);

  Eigen::Quaterniond q(double t) const { return (q0 * ExpQuaternion(w_I * t)).normalized(); }
  Eigen::Vector3d p(double t) const {
    return {0.5 * std::sin(kPi * t), 0.3 * (1 - std::cos(kPi * t)), 1.0 + 0.2 * std::sin(kPi * t + 0.3)};
  }
  Eigen::Vector3d v(double t) const {
    return kPi * Eigen::Vector3d(0.5 * std::cos(kPi * t), 0.3 * std::sin(kPi * t), 0.2 * std::cos(kPi * t + 0.3));
  }
  Eigen::Vector3d a(double t) const {
    return kPi * kPi *
           Eigen::Vector3d(-0.5 * std::sin(kPi * t), 0.3 * std::cos(kPi * t), -0.2 * std::sin(kPi * t + 0.3));
  }
  ImuSample Sample(double t) const {
    return ImuSample{t, w_I, q(t).conjugate() * (a(t) - g_W)};
  }
  NominalState State(double t) const {
    NominalState x;
    x.p_W = p(t);
    x.v_W = v(t);
    x.q_WI = q(t);
    x.g_W = g_W;
    return x;
  }
};

struct Errors {
  double p = 0, v = 0, theta = 0;
};

/// Integrates 1 s at `rate_hz` from the truth at 0 (with the sample at -h if
/// `with_previous`); the largest errors along the way.
Errors RunClosedForm(double rate_hz, bool with_previous) {
  const Trajectory tr;
  const double h = 1.0 / rate_hz;
  const int n = static_cast<int>(std::lround(rate_hz));
  ImuIntegrator integ(n + 1);
  const ImuSample prev = tr.Sample(-h);
  integ.Reset(tr.State(0.0), ErrorCovariance::Zero(), tr.Sample(0.0), with_previous ? &prev : nullptr);
  Errors e;
  for (int k = 1; k <= n; ++k) {
    const double t = k * h;
    integ.Add(tr.Sample(t));
    const NominalState& x = integ.state();
    e.p = std::max(e.p, (x.p_W - tr.p(t)).norm());
    e.v = std::max(e.v, (x.v_W - tr.v(t)).norm());
    e.theta = std::max(e.theta, LogQuaternion(tr.q(t).conjugate() * x.q_WI).norm());
  }
  return e;
}

TEST(ImuPropagationTest, NoiseFreeSamplesReproduceTheClosedFormPoseOverOneSecond) {
  const Errors e = RunClosedForm(200.0, true);
  std::printf("200 Hz, 1 s, 9.3 rad/s spin + 0.5 m translation: |dp| %.3g m, |dv| %.3g m/s, |dtheta| %.3g rad\n", e.p,
              e.v, e.theta);
  EXPECT_LT(e.p, 1e-6);
  EXPECT_LT(e.theta, 1e-6);
  EXPECT_LT(e.v, 1e-5);
  // Third order: doubling the rate divides the error by ~8.
  const Errors e400 = RunClosedForm(400.0, true);
  std::printf("400 Hz: |dp| %.3g m, |dv| %.3g m/s; ratio %.2f\n", e400.p, e400.v, e.p / e400.p);
  EXPECT_GT(e.p / e400.p, 6.0);
  // Without the sample before the start, only the first step is second order.
  const Errors e1 = RunClosedForm(200.0, false);
  std::printf("200 Hz, trapezoidal first step: |dp| %.3g m, |dtheta| %.3g rad\n", e1.p, e1.theta);
  EXPECT_LT(e1.p, 1e-6);
}

TEST(ImuPropagationTest, TheMagnusTermMakesAVaryingRateThirdOrder) {
  // w_I(t) = (2 sin 3t, 9.3 + cos 2t, 1.5 t): the rotation against RK4 at 1e-5 s.
  const auto w = [](double t) { return Eigen::Vector3d(2 * std::sin(3 * t), 9.3 + std::cos(2 * t), 1.5 * t); };
  const auto rhs = [&](double t, const Eigen::Quaterniond& q) {
    const Eigen::Quaterniond dq = q * Eigen::Quaterniond(0, w(t).x(), w(t).y(), w(t).z());
    return Eigen::Vector4d(0.5 * dq.coeffs());
  };
  const auto truth = [&](double t_end) {
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    const int n = static_cast<int>(std::lround(t_end / 1e-5));
    const double hh = t_end / n;
    for (int i = 0; i < n; ++i) {
      const double t = i * hh;
      const auto add = [](const Eigen::Quaterniond& a, const Eigen::Vector4d& d) {
        Eigen::Quaterniond r;
        r.coeffs() = a.coeffs() + d;
        return r;
      };
      const Eigen::Vector4d k1 = rhs(t, q), k2 = rhs(t + hh / 2, add(q, hh / 2 * k1)),
                            k3 = rhs(t + hh / 2, add(q, hh / 2 * k2)), k4 = rhs(t + hh, add(q, hh * k3));
      q.coeffs() += hh / 6 * (k1 + 2 * k2 + 2 * k3 + k4);
      q.normalize();
    }
    return q;
  };
  const Eigen::Quaterniond q_true = truth(1.0);
  double err[2];
  for (int i = 0; i < 2; ++i) {
    const double h = i == 0 ? 1.0 / 200 : 1.0 / 400;
    const int n = static_cast<int>(std::lround(1.0 / h));
    ImuIntegrator integ(n + 1);
    const ImuSample prev{-h, w(-h), Eigen::Vector3d(0, 0, 9.81)};
    NominalState x0;
    integ.Reset(x0, ErrorCovariance::Zero(), ImuSample{0.0, w(0.0), Eigen::Vector3d(0, 0, 9.81)}, &prev);
    for (int k = 1; k <= n; ++k) integ.Add(ImuSample{k * h, w(k * h), Eigen::Vector3d(0, 0, 9.81)});
    err[i] = LogQuaternion(q_true.conjugate() * integ.state().q_WI).norm();
  }
  std::printf("varying rate, 1 s: |dtheta| %.3g rad at 200 Hz, %.3g at 400 Hz (ratio %.2f)\n", err[0], err[1],
              err[0] / err[1]);
  EXPECT_LT(err[0], 1e-6);
  EXPECT_GT(err[0] / err[1], 6.0);
}

/// A generic state and samples for the Jacobian checks.
struct Linearization {
  NominalState x;
  ImuSample prev, cur, next;
  Linearization() {
    x.p_W = Eigen::Vector3d(1.0, -2.0, 0.5);
    x.v_W = Eigen::Vector3d(0.3, 0.7, -0.2);
    x.q_WI = Eigen::Quaterniond(Eigen::AngleAxisd(1.1, Eigen::Vector3d(0.3, -1, 0.5).normalized()));
    x.b_g = Eigen::Vector3d(0.01, -0.02, 0.03);
    x.b_a = Eigen::Vector3d(0.1, 0.05, -0.08);
    x.g_W = Eigen::Vector3d(0.1, -0.05, -9.8);
    prev = ImuSample{0.995, Eigen::Vector3d(2.0, -1.0, 9.0), Eigen::Vector3d(1.0, 2.0, 9.5)};
    cur = ImuSample{1.0, Eigen::Vector3d(2.3, -0.7, 9.3), Eigen::Vector3d(1.5, 1.0, 9.9)};
    next = ImuSample{1.006, Eigen::Vector3d(2.1, -0.2, 9.7), Eigen::Vector3d(2.0, -0.5, 10.3)};
  }
};

TEST(ImuPropagationTest, FxAndFwMatchFiniteDifferencesOnTheErrorState) {
  const Linearization L;
  for (bool with_prev : {true, false}) {
    const ImuSample* prev = with_prev ? &L.prev : nullptr;
    PropagationJacobians J;
    const NominalState y0 = Propagate(L.x, prev, L.cur, L.next, &J);
    const double eps = 1e-6;
    ErrorCovariance F_fd;
    for (int i = 0; i < kErrorStateSize; ++i) {
      ErrorVector d = ErrorVector::Zero();
      d[i] = eps;
      const NominalState yp = Propagate(BoxPlus(L.x, d), prev, L.cur, L.next);
      const NominalState ym = Propagate(BoxPlus(L.x, -d), prev, L.cur, L.next);
      F_fd.col(i) = (BoxMinus(yp, y0) - BoxMinus(ym, y0)) / (2 * eps);
    }
    const double fx_err = (F_fd - J.F_x).cwiseAbs().maxCoeff();
    // F_w: the same offset added to the step's gyro (accel) samples; bias increments.
    NoiseJacobian G_fd = NoiseJacobian::Zero();
    for (int i = 0; i < 6; ++i) {
      Eigen::Vector3d e = Eigen::Vector3d::Zero();
      e[i % 3] = eps;
      ImuSample s[2][3] = {{L.prev, L.cur, L.next}, {L.prev, L.cur, L.next}};
      for (int sign = 0; sign < 2; ++sign) {
        for (ImuSample& q : s[sign]) (i < 3 ? q.gyro : q.accel) += (sign == 0 ? 1.0 : -1.0) * e;
      }
      const NominalState yp = Propagate(L.x, with_prev ? &s[0][0] : nullptr, s[0][1], s[0][2]);
      const NominalState ym = Propagate(L.x, with_prev ? &s[1][0] : nullptr, s[1][1], s[1][2]);
      // w_m = w + b_g + n_g: the noise is a sample offset, so dx'/dn = -dx'/d(offset).
      G_fd.col(i) = -(BoxMinus(yp, y0) - BoxMinus(ym, y0)) / (2 * eps);
    }
    G_fd.block<3, 3>(kBg, 6).setIdentity();
    G_fd.block<3, 3>(kBa, 9).setIdentity();
    const double fw_err = (G_fd - J.F_w).cwiseAbs().maxCoeff();
    std::printf("%s: max |F_x - FD| %.3g (max |F_x| %.3g), max |F_w - FD| %.3g\n",
                with_prev ? "3 samples" : "2 samples", fx_err, J.F_x.cwiseAbs().maxCoeff(), fw_err);
    EXPECT_LT(fx_err, 1e-6);
    EXPECT_LT(fw_err, 1e-6);
  }
}

TEST(ImuPropagationTest, ACovariancePropagatesSymmetricAndGrows) {
  const Linearization L;
  ImuNoiseDensities n{6.6e-5, 9.8e-4, 2e-5, 1e-4};
  ImuIntegrator integ(8, n);
  ErrorCovariance P0 = ErrorCovariance::Identity() * 1e-6;
  integ.Reset(L.x, P0, L.cur, &L.prev);
  integ.Add(L.next);
  PropagationJacobians J;
  Propagate(L.x, &L.prev, L.cur, L.next, &J);
  ErrorCovariance expected = J.F_x * P0 * J.F_x.transpose() +
                             J.F_w * DiscreteNoiseCovariance(n, L.next.t - L.cur.t) * J.F_w.transpose();
  EXPECT_LT((integ.covariance() - expected).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ((integ.covariance() - integ.covariance().transpose()).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_GT(integ.covariance().diagonal().segment<3>(kP).minCoeff(), 1e-6);
  Eigen::SelfAdjointEigenSolver<ErrorCovariance> eig(integ.covariance());
  EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
}

TEST(ImuPropagationTest, AConstantBiasInTheDataIsRemovedWhenTheStateHoldsIt) {
  const Trajectory tr;
  const Eigen::Vector3d bg(0.02, -0.015, 0.03), ba(0.12, -0.07, 0.2);
  const double h = 1.0 / 200;
  ImuIntegrator clean(256), biased(256), ignored(256);
  NominalState x0 = tr.State(0.0), xb = x0;
  xb.b_g = bg;
  xb.b_a = ba;
  const auto bias = [&](ImuSample s) {
    s.gyro += bg;
    s.accel += ba;
    return s;
  };
  const ImuSample prev = tr.Sample(-h), prev_b = bias(prev);
  clean.Reset(x0, ErrorCovariance::Zero(), tr.Sample(0.0), &prev);
  biased.Reset(xb, ErrorCovariance::Zero(), bias(tr.Sample(0.0)), &prev_b);
  ignored.Reset(x0, ErrorCovariance::Zero(), bias(tr.Sample(0.0)), &prev_b);
  for (int k = 1; k <= 200; ++k) {
    clean.Add(tr.Sample(k * h));
    biased.Add(bias(tr.Sample(k * h)));
    ignored.Add(bias(tr.Sample(k * h)));
  }
  const double dp = (biased.state().p_W - clean.state().p_W).norm();
  const double dth = LogQuaternion(clean.state().q_WI.conjugate() * biased.state().q_WI).norm();
  const double dp_ignored = (ignored.state().p_W - clean.state().p_W).norm();
  std::printf("bias held: |dp| %.3g m, |dtheta| %.3g rad; bias ignored: |dp| %.3g m\n", dp, dth, dp_ignored);
  EXPECT_LT(dp, 1e-12);
  EXPECT_LT(dth, 1e-12);
  EXPECT_LT((biased.state().v_W - clean.state().v_W).norm(), 1e-12);
  EXPECT_GT(dp_ignored, 0.05);  // the bias matters
}

TEST(ImuPropagationTest, BadInputIsRejectedByName) {
  const Linearization L;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  ImuSample bad = L.next;
  bad.gyro.y() = nan;
  EXPECT_MESSAGE(Propagate(L.x, &L.prev, L.cur, bad), "next", "gyro");
  bad = L.cur;
  bad.accel.x() = std::numeric_limits<double>::infinity();
  EXPECT_MESSAGE(Propagate(L.x, &L.prev, bad, L.next), "current", "accel");
  bad = L.next;
  bad.t = nan;
  EXPECT_MESSAGE(Propagate(L.x, nullptr, L.cur, bad), "t ");
  bad = L.next;
  bad.t = L.cur.t;
  EXPECT_MESSAGE(Propagate(L.x, nullptr, L.cur, bad), "dt must be positive");
  bad.t = L.cur.t - 0.001;
  EXPECT_MESSAGE(Propagate(L.x, nullptr, L.cur, bad), "dt must be positive");
  EXPECT_MESSAGE(Propagate(L.x, &L.next, L.cur, L.next), "previous dt");
  EXPECT_THROW(Propagate(L.x, nullptr, L.cur, bad), std::invalid_argument);
  // The integrator rejects a bad sample and keeps its state.
  ImuIntegrator integ(8);
  integ.Reset(L.x, ErrorCovariance::Zero(), L.cur);
  ImuSample nan_sample = L.next;
  nan_sample.accel.z() = nan;
  EXPECT_MESSAGE(integ.Add(nan_sample), "accel");
  EXPECT_EQ(integ.time(), L.cur.t);
  EXPECT_EQ(integ.poses().size(), 1u);
  EXPECT_MESSAGE(DiscreteNoiseCovariance(ImuNoiseDensities{-1, 0, 0, 0}, 0.005), "gyro_noise");
  EXPECT_MESSAGE(DiscreteNoiseCovariance(ImuNoiseDensities{}, 0.0), "dt");
  EXPECT_MESSAGE(ImuIntegrator(1), "reserve_samples");
  EXPECT_MESSAGE(integ.PoseAt(L.next.t), "outside");
}

TEST(ImuPropagationTest, TheIntegratorRecordsEveryPoseAndAllocatesNothingPerSample) {
  const Trajectory tr;
  const double h = 1.0 / 200;
  ImuIntegrator integ(32, ImuNoiseDensities{6.6e-5, 9.8e-4, 2e-5, 1e-4});
  integ.Reset(tr.State(0.0), ErrorCovariance::Identity() * 1e-4, tr.Sample(0.0));
  long allocations = -1;
  int k = 0;
  for (int frame = 0; frame < 5; ++frame) {
    if (frame > 0) integ.BeginFrame();
    ASSERT_EQ(integ.poses().size(), 1u);
    spinner::testing::CountAllocations count;
    for (int i = 0; i < 20; ++i) integ.Add(tr.Sample(++k * h));
    allocations = count.count();
    EXPECT_EQ(allocations, 0) << frame;
    ASSERT_EQ(integ.poses().size(), 21u);
    EXPECT_DOUBLE_EQ(integ.poses().front().t, (k - 20) * h);
    EXPECT_DOUBLE_EQ(integ.poses().back().t, k * h);
  }
  // PoseAt: the sample poses exactly, slerp in between.
  const auto& poses = integ.poses();
  const ImuPose at = integ.PoseAt(poses[3].t);
  EXPECT_LT((at.p_W - poses[3].p_W).norm(), 1e-15);
  const double tm = 0.5 * (poses[3].t + poses[4].t);
  const ImuPose mid = integ.PoseAt(tm);
  EXPECT_LT((mid.p_W - 0.5 * (poses[3].p_W + poses[4].p_W)).norm(), 1e-12);
  EXPECT_LT(LogQuaternion(tr.q(tm).conjugate() * mid.q_WI).norm(), 1e-6);  // constant spin: slerp is exact
  EXPECT_LT((mid.p_W - tr.p(tm)).norm(), 1e-4);  // the chord of a smooth path
}

}  // namespace
}  // namespace spinner::systems::estimators
