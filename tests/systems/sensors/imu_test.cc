// The Imu at rest and spinning against the rigid-body truth, its noise
// against its configured densities (Allan deviation), determinism, limits.
#include "spinner/systems/sensors/imu.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "tests/systems/sensors/imu_run.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

using testing::RunImu;

/// Overlapping Allan deviation of x at cluster size m.
double AllanDeviation(const std::vector<double>& x, int m) {
  std::vector<double> c(x.size() + 1, 0.0);
  for (size_t i = 0; i < x.size(); ++i) c[i + 1] = c[i] + x[i];
  double sum = 0.0;
  int count = 0;
  for (size_t k = 0; k + 2 * static_cast<size_t>(m) <= x.size(); ++k) {
    const double a = (c[k + m] - c[k]) / m, b = (c[k + 2 * m] - c[k + m]) / m;
    sum += (b - a) * (b - a);
    ++count;
  }
  return std::sqrt(0.5 * sum / count);
}

ImuParams WhiteOnly() {
  ImuParams p;
  p.gyro.bias_random_walk = p.accel.bias_random_walk = 0.0;
  p.gyro.turn_on_bias_sigma = p.accel.turn_on_bias_sigma = 0.0;
  p.gyro.scale_error_sigma = p.accel.scale_error_sigma = 0.0;
  p.gyro.resolution = p.accel.resolution = 0.0;
  return p;
}

TEST(ImuTest, AtRestReadsGravityAndZeroRateWithinItsNoise) {
  for (bool full_model : {false, true}) {
    const ImuParams p = full_model ? ImuParams{} : WhiteOnly();
    const Imu imu(p);
    const auto y = RunImu(p, PrescribedSpinParams{}, 20.0);
    ASSERT_EQ(y.size(), 4000u);
    Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
    for (const auto& s : y) mean += s / static_cast<double>(y.size());
    // The truth: zero rate, and gravity's reaction in the tilted frame I.
    const Eigen::Vector3d g_I = p.q_BI.conjugate() * Eigen::Vector3d(0, 0, 9.81);
    const double n = static_cast<double>(y.size());
    for (int i = 0; i < 6; ++i) {
      const ImuTriadNoise& t = i < 3 ? p.gyro : p.accel;
      const double truth = i < 3 ? 0.0 : g_I[i - 3];
      // White noise of the mean, the random walk's spread over 20 s, the drawn turn-on bias.
      const double tol = 5 * t.white_noise_density * std::sqrt(p.rate_hz) / std::sqrt(n) +
                         3 * t.bias_random_walk * std::sqrt(20.0) + std::abs(imu.turn_on_bias()[i]) +
                         std::abs(imu.scale_error()[i] * truth) + t.resolution;
      EXPECT_NEAR(mean[i], truth, tol) << "axis " << i << (full_model ? " (full model)" : "");
    }
    EXPECT_NEAR(mean.tail<3>().norm(), 9.81, full_model ? 0.3 : 0.002);
  }
}

TEST(ImuTest, AllanDeviationAtOneSecondMatchesTheDensities) {
  const ImuParams p = WhiteOnly();
  const auto y = RunImu(p, PrescribedSpinParams{}, 1200.0);
  const int m = static_cast<int>(p.rate_hz);  // tau = 1 s
  for (int i = 0; i < 6; ++i) {
    std::vector<double> x;
    x.reserve(y.size());
    for (const auto& s : y) x.push_back(s[i]);
    const double expected = i < 3 ? p.gyro.white_noise_density : p.accel.white_noise_density;
    const double adev = AllanDeviation(x, m);
    std::printf("axis %d: Allan deviation at 1 s %.4g, density %.4g (ratio %.3f)\n", i, adev, expected, adev / expected);
    EXPECT_NEAR(adev, expected, 0.10 * expected) << "axis " << i;
    // And per sample: sigma = N sqrt(rate).
    double mean = 0, var = 0;
    for (double v : x) mean += v / x.size();
    for (double v : x) var += (v - mean) * (v - mean) / (x.size() - 1);
    EXPECT_NEAR(std::sqrt(var), expected * std::sqrt(p.rate_hz), 0.02 * expected * std::sqrt(p.rate_hz));
  }
}

TEST(ImuTest, BiasRandomWalkGrowsAsConfigured) {
  ImuParams p = WhiteOnly();
  p.gyro.white_noise_density = p.accel.white_noise_density = 0.0;
  p.gyro.bias_random_walk = 1e-3;
  p.accel.bias_random_walk = 2e-3;
  const auto y = RunImu(p, PrescribedSpinParams{}, 2000.0);
  const int m = static_cast<int>(10 * p.rate_hz);  // tau = 10 s: K sqrt(tau / 3)
  double ratio = 0.0;
  for (int i = 0; i < 6; ++i) {
    std::vector<double> x;
    for (const auto& s : y) x.push_back(s[i]);
    const double K = i < 3 ? p.gyro.bias_random_walk : p.accel.bias_random_walk;
    ratio += AllanDeviation(x, m) / (K * std::sqrt(10.0 / 3.0)) / 6;
  }
  EXPECT_NEAR(ratio, 1.0, 0.15);  // six axes averaged; each is a 200-cluster estimate
}

TEST(ImuTest, SpinningReadsTheRigidBodyRateAndCentripetalAcceleration) {
  ImuParams p = WhiteOnly();
  p.gyro.white_noise_density = p.accel.white_noise_density = 0.0;
  PrescribedSpinParams b;
  b.yaw_rate_rad_s = 9.3;
  b.roll_rad = 0.1;
  const auto y = RunImu(p, b, 1.0);
  const Eigen::Matrix3d R_BI = p.q_BI.toRotationMatrix();
  const PrescribedSpin spin(b);
  for (size_t k = 0; k < y.size(); ++k) {
    const double t = static_cast<double>(k) / p.rate_hz;  // the held sample was taken at t_k
    const Eigen::Matrix3d R_WI = spin.CalcPose(t).linear() * R_BI;
    const Eigen::Vector3d w(0, 0, 9.3);
    const Eigen::Vector3d r = spin.CalcPose(t).linear() * p.p_BI_m;
    const Eigen::Vector3d a = w.cross(w.cross(r));
    EXPECT_LT((y[k].head<3>() - R_WI.transpose() * w).norm(), 1e-12);
    EXPECT_LT((y[k].tail<3>() - R_WI.transpose() * (a - p.gravity_W)).norm(), 1e-12);
  }
  // The Mid-360's IMU sits 2.3 cm off the spin axis: 2 m/s^2 of centripetal acceleration at 9.3 rad/s.
  EXPECT_NEAR(std::hypot(p.p_BI_m.x(), p.p_BI_m.y()), 0.0233, 0.0005);
}

TEST(ImuTest, SaturatesAt2000DegPerSecondAnd16G) {
  ImuParams p = WhiteOnly();
  p.gyro.white_noise_density = p.accel.white_noise_density = 0.0;
  PrescribedSpinParams b;
  b.yaw_rate_rad_s = 90.0;  // 5200 deg/s; 90^2 * 0.0233 m = 189 m/s^2 = 19 g at the mount
  const auto y = RunImu(p, b, 0.1);
  double gmax = 0, amax = 0;
  for (const auto& s : y) {
    gmax = std::max(gmax, s.head<3>().cwiseAbs().maxCoeff());
    amax = std::max(amax, s.tail<3>().cwiseAbs().maxCoeff());
  }
  EXPECT_DOUBLE_EQ(gmax, 2000.0 * 3.14159265358979323846 / 180.0);
  EXPECT_DOUBLE_EQ(amax, 16 * 9.80665);
}

TEST(ImuTest, SameSeedSameStream) {
  ImuParams p;
  const auto a = RunImu(p, PrescribedSpinParams{}, 1.0), b = RunImu(p, PrescribedSpinParams{}, 1.0);
  p.seed = 2;
  const auto c = RunImu(p, PrescribedSpinParams{}, 1.0);
  ASSERT_EQ(a.size(), c.size());
  for (size_t k = 0; k < a.size(); ++k) EXPECT_EQ(a[k], b[k]);
  EXPECT_NE(a[10], c[10]);
  EXPECT_NE(Imu(p).turn_on_bias(), Imu(ImuParams{}).turn_on_bias());
}

TEST(ImuTest, BadParametersAreNamed) {
  ImuParams p;
  p.gyro.white_noise_density = -1.0;
  EXPECT_MESSAGE(Imu{p}, "gyro.white_noise_density", ">= 0");
  p = ImuParams{};
  p.accel.saturation = 0.0;
  EXPECT_MESSAGE(Imu{p}, "accel.saturation", "positive");
  p = ImuParams{};
  p.rate_hz = 0.0;
  EXPECT_MESSAGE(Imu{p}, "rate_hz");
}

}  // namespace
}  // namespace spinner::systems
