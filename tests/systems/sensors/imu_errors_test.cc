// The Imu's deterministic errors against closed forms: a constant bias, a constant scale error,
// g-sensitivity, rotor vibration (sample by sample, and its alias in the spectrum), the stamps'
// time offset; and the errors a diagram or a parameter set gets wrong.
#include <cmath>
#include <complex>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/sensors/imu.h"
#include "tests/systems/sensors/imu_run.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// An error-free IMU at the body's origin, axes along B: every sample is its truth.
ImuParams Exact() {
  ImuParams p;
  for (ImuTriadNoise* n : {&p.gyro, &p.accel}) {
    n->white_noise_density = n->bias_random_walk = n->turn_on_bias_sigma = n->scale_error_sigma = 0.0;
    n->resolution = 0.0;
  }
  p.q_BI = Eigen::Quaterniond::Identity();
  p.p_BI_m.setZero();
  return p;
}

using testing::RunStamped;

TEST(ImuErrorsTest, AConstantBiasAddsToTheTruthOnAverage) {
  ImuParams p = Exact();
  p.gyro.white_noise_density = 6.6e-5;
  p.accel.white_noise_density = 9.8e-4;
  p.gyro.bias = Eigen::Vector3d(0.0087, -0.004, 0.002);
  p.accel.bias = Eigen::Vector3d(0.2, -0.1, 0.05);
  const auto y = RunStamped(p, PrescribedSpinParams{}, 20.0);
  ASSERT_EQ(y.size(), 4000u);
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  for (const auto& s : y) mean += s.tail<6>() / static_cast<double>(y.size());
  const Eigen::Vector3d f(0.0, 0.0, 9.81);  // level and at rest: gravity's reaction
  for (int i = 0; i < 3; ++i) {
    // 5 sigma of the mean of 4000 white samples (N sqrt(rate) / sqrt(n)).
    EXPECT_NEAR(mean[i], p.gyro.bias[i], 5.0 * 6.6e-5 * std::sqrt(200.0 / 4000.0)) << i;
    EXPECT_NEAR(mean[3 + i], f[i] + p.accel.bias[i], 5.0 * 9.8e-4 * std::sqrt(200.0 / 4000.0)) << i;
  }
}

TEST(ImuErrorsTest, AConstantScaleErrorScalesAConstantRate) {
  ImuParams p = Exact();
  p.gyro.scale_error = Eigen::Vector3d(0.0, 0.0, 0.005);
  PrescribedSpinParams b;
  b.yaw_rate_rad_s = 9.3;
  const auto y = RunStamped(p, b, 1.0);
  ASSERT_FALSE(y.empty());
  for (const auto& s : y) {
    EXPECT_NEAR(s[3], 1.005 * 9.3, 1e-12);
    EXPECT_NEAR(s[1], 0.0, 1e-12);
  }
  // Added to the drawn scale error s: y = (1 + s + s_c) truth.
  p.gyro.scale_error_sigma = 3e-3;
  const double s_z = Imu(p).scale_error()[2];
  EXPECT_NEAR(RunStamped(p, b, 0.1).back()[3], (1.0 + s_z + 0.005) * 9.3, 1e-12);
}

TEST(ImuErrorsTest, GSensitivityOnALevelImuAtRestReadsGzTimesG) {
  ImuParams p = Exact();
  const double G = 0.1 * kPi / 180.0 / 9.80665;  // 0.1 deg/s per g, in rad/s per m/s^2
  p.gyro_g_sensitivity_rad_s_per_m_s2 = Eigen::Vector3d(G, 2 * G, 3 * G);
  const auto y = RunStamped(p, PrescribedSpinParams{}, 1.0);
  for (const auto& s : y) {
    EXPECT_NEAR(s[1], 0.0, 1e-15);  // no specific force on x and y
    EXPECT_NEAR(s[2], 0.0, 1e-15);
    EXPECT_NEAR(s[3], 3 * G * 9.81, 1e-15);
  }
}

TEST(ImuErrorsTest, VibrationIsTheRotorsRotatingVectorSampledAtTheImuRate) {
  ImuParams p = Exact();
  p.vibration.accel_m_s2 = 3.0;
  p.vibration.gyro_rad_s = 0.05;
  p.vibration.harmonics = {1.0, 3.0};
  // Rotor 0 at 16,300 rpm (271.67 Hz: 71.67 Hz after sampling at 200 Hz; its third harmonic,
  // 815 Hz, at 15 Hz); rotors 1 and 2 stopped (constant vectors at their phases).
  const Eigen::Vector3d rpm(16300.0, 0.0, 0.0);
  const double fs = p.rate_hz, f = rpm[0] / 60.0;
  const Imu imu(p);
  const Eigen::Vector3d phi = imu.rotor_phase();
  const auto y = RunStamped(p, PrescribedSpinParams{}, 6.0, rpm);
  ASSERT_EQ(y.size(), 1200u);
  // Sample by sample: theta_0,k = phi_0 + 2 pi f k / fs; spins +1, -1, -1 (rotor 0 turns about +z_B).
  for (size_t k = 0; k < y.size(); ++k) {
    Eigen::Vector3d v = Eigen::Vector3d::Zero();
    const double theta[3] = {phi[0] + 2 * kPi * f * static_cast<double>(k) / fs, phi[1], phi[2]};
    const double spin[3] = {1.0, -1.0, -1.0};
    for (int i = 0; i < 3; ++i) {
      for (double h : {1.0, 3.0}) v += Eigen::Vector3d(std::cos(h * theta[i]), spin[i] * std::sin(h * theta[i]), 0.0);
    }
    ASSERT_LT((y[k].segment<3>(1) - 0.05 * v).norm(), 1e-9) << k;
    ASSERT_LT((y[k].segment<3>(4) - (3.0 * v + Eigen::Vector3d(0, 0, 9.81))).norm(), 1e-8) << k;
  }
  // The spectrum of the sampled accel x: the configured amplitude at the aliased frequencies
  // |h f - round(h f / fs) fs|, whole bins of the 6 s record.
  const int n = static_cast<int>(y.size());
  auto amplitude = [&](double freq, int axis) {
    std::complex<double> sum = 0.0;
    for (int k = 0; k < n; ++k) sum += y[k][axis] * std::polar(1.0, -2 * kPi * freq * k / fs);
    return 2.0 * std::abs(sum) / n;
  };
  for (double h : {1.0, 3.0}) {
    const double alias = std::abs(h * f - std::round(h * f / fs) * fs);
    EXPECT_NEAR(alias, h == 1.0 ? 71.6667 : 15.0, 1e-3);
    EXPECT_NEAR(amplitude(alias, 4), 3.0, 1e-6) << h;   // accel x
    EXPECT_NEAR(amplitude(alias, 5), 3.0, 1e-6) << h;   // accel y
    EXPECT_NEAR(amplitude(alias, 1), 0.05, 1e-8) << h;  // gyro x
  }
  EXPECT_LT(amplitude(40.0, 4), 1e-6);  // and nothing elsewhere
}

// With the IMU's low-pass, each alias keeps the Butterworth gain of its true frequency:
// |H| = 1 / sqrt(1 + (f / f_c)^4), in closed form.
TEST(ImuErrorsTest, TheAntiAliasFilterScalesEachHarmonicByItsGain) {
  ImuParams p = Exact();
  p.vibration.accel_m_s2 = 3.0;
  p.vibration.harmonics = {1.0, 3.0};
  p.vibration.filter_cutoff_hz = 100.0;
  const Eigen::Vector3d rpm(16300.0, 0.0, 0.0);
  const double fs = p.rate_hz, f = rpm[0] / 60.0;
  const auto y = RunStamped(p, PrescribedSpinParams{}, 6.0, rpm);
  const int n = static_cast<int>(y.size());
  auto amplitude = [&](double freq, int axis) {
    std::complex<double> sum = 0.0;
    for (int k = 0; k < n; ++k) sum += y[static_cast<size_t>(k)][axis] * std::polar(1.0, -2 * kPi * freq * k / fs);
    return 2.0 * std::abs(sum) / n;
  };
  for (double h : {1.0, 3.0}) {
    const double alias = std::abs(h * f - std::round(h * f / fs) * fs);
    const double r = h * f / 100.0, gain = 1.0 / std::sqrt(1.0 + r * r * r * r);
    EXPECT_NEAR(amplitude(alias, 4), 3.0 * gain, 1e-6) << h;  // 0.394 at 1x, 0.0452 at 3x
  }
  double gain = 0, phase = 0;
  ButterworthResponse(100.0, 100.0, &gain, &phase);  // at the cutoff: -3 dB, -90 deg
  EXPECT_NEAR(gain, 1.0 / std::sqrt(2.0), 1e-15);
  EXPECT_NEAR(phase, -kPi / 2, 1e-15);
  ButterworthResponse(1e-3, 100.0, &gain, &phase);
  EXPECT_NEAR(gain, 1.0, 1e-12);
}

/// Rotor 0's speed rpm0 + slope t (rev/min), rotors 1 and 2 stopped.
class RampRpm final : public LeafSystem {
 public:
  RampRpm(double rpm0, double slope) : rpm0_(rpm0), slope_(slope) {
    DeclareVectorOutputPort("rpm", 3, &RampRpm::Calc, OutputDependence::kStateOnly);
  }

 private:
  void Calc(const Context& c, Eigen::VectorXd* y) const { *y = Eigen::Vector3d(rpm0_ + slope_ * c.get_time(), 0, 0); }
  double rpm0_, slope_;
};

TEST(ImuErrorsTest, VibrationFollowsAChangingRotorSpeedByItsIntegratedAngle) {
  // A linear spin-up from 9000 to 19,000 rpm over 2 s: the trapezoidal angle is exact for it,
  // theta_0(t) = phi_0 + 2 pi (rpm0 t + slope t^2 / 2) / 60.
  ImuParams p = Exact();
  p.vibration.accel_m_s2 = 1.0;
  p.vibration.harmonics = {1.0};
  const double rpm0 = 9000.0, slope = 5000.0;
  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<PrescribedSpin>("body", PrescribedSpinParams{});
  auto* imu = builder.AddNamedSystem<Imu>("imu", p);
  auto* rotors = builder.AddNamedSystem<RampRpm>("rotors", rpm0, slope);
  VectorLogOptions log_options;
  log_options.period = 1.0 / p.rate_hz;
  log_options.offset = 0.5 / p.rate_hz;
  auto* log = builder.AddNamedSystem<VectorLog>("log", 6, log_options);
  builder.Connect(body->get_pose_output_port(), imu->get_pose_input_port());
  builder.Connect(body->get_velocity_output_port(), imu->get_velocity_input_port());
  builder.Connect(body->get_acceleration_output_port(), imu->get_acceleration_input_port());
  builder.Connect(rotors->get_output_port(0), imu->get_rotor_speed_input_port());
  builder.Connect(imu->get_imu_output_port(), log->get_input_port(0));
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  sim.AdvanceTo(2.0);
  const VectorLogRecord& rec = log->GetLog(diagram->GetSubsystemContext(*log, sim.get_context()));
  ASSERT_EQ(rec.num_samples(), 400);
  const Eigen::Vector3d phi = imu->rotor_phase();
  const double still = std::cos(phi[1]) + std::cos(phi[2]);
  for (int k = 0; k < rec.num_samples(); ++k) {
    const double t = k / p.rate_hz;
    const double theta = phi[0] + 2 * kPi * (rpm0 * t + 0.5 * slope * t * t) / 60.0;
    ASSERT_NEAR(rec.value(k)[3], std::cos(theta) + still, 1e-8) << k;
  }
}

TEST(ImuErrorsTest, VibrationWithoutRotorSpeedsIsAnError) {
  ImuParams p = Exact();
  p.vibration.accel_m_s2 = 1.0;
  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<PrescribedSpin>("body", PrescribedSpinParams{});
  auto* imu = builder.AddNamedSystem<Imu>("imu", p);
  builder.Connect(body->get_pose_output_port(), imu->get_pose_input_port());
  builder.Connect(body->get_velocity_output_port(), imu->get_velocity_input_port());
  builder.Connect(body->get_acceleration_output_port(), imu->get_acceleration_input_port());
  EXPECT_MESSAGE(builder.Build(), "rotor_speed", "vector[3]", "'::imu'", "neither connected");
  // Without vibration there is no such port.
  EXPECT_FALSE(Imu(Exact()).has_rotor_speed_input_port());
  EXPECT_MESSAGE(Imu(Exact()).get_rotor_speed_input_port(), "rotor_speed", "vibration");
}

TEST(ImuErrorsTest, TheTimeOffsetShiftsTheStampsExactlyAndNothingElse) {
  ImuParams p = Exact();
  p.gyro.white_noise_density = 6.6e-5;
  PrescribedSpinParams b;
  b.yaw_rate_rad_s = 9.3;
  b.roll_rad = 0.1;
  const auto y0 = RunStamped(p, b, 1.0);
  p.time_offset_s = 0.005;
  const auto y1 = RunStamped(p, b, 1.0);
  p.time_offset_s = -0.0075;
  const auto y2 = RunStamped(p, b, 1.0);
  ASSERT_EQ(y0.size(), y1.size());
  for (size_t k = 0; k < y0.size(); ++k) {
    EXPECT_EQ(y0[k][0], static_cast<double>(k) / 200.0);
    EXPECT_EQ(y1[k][0], static_cast<double>(k) / 200.0 + 0.005);
    EXPECT_EQ(y2[k][0], static_cast<double>(k) / 200.0 - 0.0075);
    EXPECT_EQ(y0[k].tail<6>(), y1[k].tail<6>());  // measured at t_k all the same
  }
}

TEST(ImuErrorsTest, BadErrorParametersAreNamed) {
  ImuParams p = Exact();
  p.vibration.harmonics = {1.0, -3.0};
  EXPECT_MESSAGE(Imu{p}, "vibration.harmonics", "positive");
  p = Exact();
  p.vibration.accel_m_s2 = -1.0;
  EXPECT_MESSAGE(Imu{p}, "vibration.accel_m_s2", ">= 0");
  p = Exact();
  p.gyro.bias = Eigen::Vector3d(0.0, NAN, 0.0);
  EXPECT_MESSAGE(Imu{p}, "gyro.bias", "finite");
  p = Exact();
  p.time_offset_s = INFINITY;
  EXPECT_MESSAGE(Imu{p}, "time_offset_s");
}

}  // namespace
}  // namespace spinner::systems
