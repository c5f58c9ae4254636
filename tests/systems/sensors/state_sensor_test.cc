// StateSensor: the truth with zero sigmas, each error's statistics against
// its sigma (white noise, Gauss-Markov drift, attitude rotation, rate bias),
// seeding, the delay in whole samples, bad parameters, non-finite input.
#include "spinner/systems/sensors/state_sensor.h"

#include <cmath>
#include <memory>
#include <set>
#include <utility>
#include <vector>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;
using vehicle::BodyState;

constexpr double kPi = 3.14159265358979323846;

/// A state [13] that is a function of the sample index j = round(t * rate)
/// alone, so the sensor's sample at t_k reads Value(k) exactly. Samples in
/// `bad` output a NaN position (or, for j in `zero_q`, a zero quaternion).
class TruthSource final : public LeafSystem {
 public:
  TruthSource(double rate_hz, std::set<long long> bad, std::set<long long> zero_q)
      : rate_hz_(rate_hz), bad_(std::move(bad)), zero_q_(std::move(zero_q)) {
    DeclareVectorOutputPort("state", BodyState::kSize, &TruthSource::Calc, OutputDependence::kStateOnly);
  }
  static VectorXd Value(long long j) {
    const double s = static_cast<double>(j);
    const Quaterniond q(Eigen::AngleAxisd(0.01 * s, Vector3d(1, 2, 3).normalized()));  // w < 0 at times
    BodyState x;
    x.p_W = Vector3d(10 * std::sin(1e-3 * s), 5 * std::cos(2e-3 * s), 0.01 * s);
    x.q_WB = q;
    x.v_W = Vector3d(std::sin(0.01 * s), -2.0, 0.5 * std::cos(3e-3 * s));
    x.w_B = Vector3d(0.1 * std::sin(0.02 * s), 0.2, 30.0 + std::cos(0.01 * s));
    return x.ToVector();
  }

 private:
  void Calc(const Context& c, VectorXd* y) const {
    const long long j = std::llround(c.get_time() * rate_hz_);
    *y = Value(j);
    if (bad_.count(j)) (*y)[0] = std::nan("");
    if (zero_q_.count(j)) BodyState::QuaternionCoeffs(*y).setZero();
  }
  double rate_hz_;
  std::set<long long> bad_, zero_q_;
};

struct SensorRun {
  std::vector<double> times;
  std::vector<VectorXd> measured, status;
};

/// Runs truth -> sensor to t_end, logging both outputs `per_sample` times per
/// sample period, the first at `offset` periods (between samples: the held value).
SensorRun RunSensor(const StateSensorParams& p, double t_end, int per_sample = 1, double offset = 0.5,
              std::set<long long> bad = {}, std::set<long long> zero_q = {}) {
  DiagramBuilder builder;
  auto* truth = builder.AddNamedSystem<TruthSource>("truth", p.rate_hz, bad, zero_q);
  auto* sensor = builder.AddNamedSystem<StateSensor>("sensor", p);
  VectorLogOptions o;
  o.period = 1.0 / (p.rate_hz * per_sample);
  o.offset = offset / p.rate_hz;
  auto* log_m = builder.AddNamedSystem<VectorLog>("log_m", 13, o);
  auto* log_s = builder.AddNamedSystem<VectorLog>("log_s", 2, o);
  builder.Connect(truth->get_output_port(0), sensor->get_state_input_port());
  builder.Connect(sensor->get_state_measured_output_port(), log_m->get_input_port(0));
  builder.Connect(sensor->get_status_output_port(), log_s->get_input_port(0));
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  sim.AdvanceTo(t_end);
  const VectorLogRecord& m = log_m->GetLog(diagram->GetSubsystemContext(*log_m, sim.get_context()));
  const VectorLogRecord& s = log_s->GetLog(diagram->GetSubsystemContext(*log_s, sim.get_context()));
  SensorRun run;
  for (int k = 0; k < m.num_samples(); ++k) {
    run.times.push_back(m.time(k));
    run.measured.emplace_back(m.value(k));
    run.status.emplace_back(s.value(k));
  }
  return run;
}

StateSensorParams ZeroSigmas() {
  StateSensorParams p;
  p.sigma_position_m = p.sigma_position_drift_m = p.sigma_velocity_m_s = p.sigma_attitude_rad = 0.0;
  p.sigma_rate_rad_s = p.sigma_rate_bias_rad_s = 0.0;
  return p;
}

Quaterniond Quat(const VectorXd& x) { return BodyState::Attitude(x); }

/// Mean and sample standard deviation.
struct Moments {
  double mean, std;
};
Moments MomentsOf(const std::vector<double>& v) {
  double sum = 0, sum2 = 0;
  for (double e : v) sum += e;
  const double mean = sum / v.size();
  for (double e : v) sum2 += (e - mean) * (e - mean);
  return {mean, std::sqrt(sum2 / (v.size() - 1))};
}

void ExpectWhite(const std::vector<double>& e, double sigma, const char* what) {
  const Moments m = MomentsOf(e);
  const double n = static_cast<double>(e.size());
  EXPECT_NEAR(m.mean, 0.0, 4.0 * sigma / std::sqrt(n)) << what;
  EXPECT_NEAR(m.std, sigma, 0.03 * sigma) << what;
}

TEST(StateSensorTest, ZeroSigmasGiveTheTruthAtTheSamplesAndHoldIt) {
  const StateSensorParams p = ZeroSigmas();
  // Four logs per period, at 0.1, 0.35, 0.6, 0.85 periods after each sample.
  const SensorRun run = RunSensor(p, 1.0, 4, 0.1);
  ASSERT_EQ(run.measured.size(), 800u);
  int held = 0;
  for (size_t i = 0; i < run.measured.size(); ++i) {
    const long long k = static_cast<long long>(std::floor(run.times[i] * p.rate_hz));
    EXPECT_EQ(k, static_cast<long long>(i / 4));
    for (int r = 0; r < 13; ++r) EXPECT_EQ(run.measured[i][r], TruthSource::Value(k)[r]) << i << " " << r;
    // The truth has moved on (to sample k + 1's) for the later logs; the output has not.
    if (run.measured[i] != TruthSource::Value(std::llround(run.times[i] * p.rate_hz))) ++held;
    EXPECT_EQ(run.status[i][0], static_cast<double>(k + 1));
    EXPECT_EQ(run.status[i][1], 0.0);
  }
  EXPECT_EQ(held, 400);
}

TEST(StateSensorTest, OutputsAreZeroBeforeTheFirstSampleAndDependOnStateOnly) {
  const StateSensor sensor;
  auto context = sensor.CreateDefaultContext();
  EXPECT_EQ(sensor.get_state_measured_output_port().Eval(*context), VectorXd::Zero(BodyState::kSize));
  EXPECT_EQ(sensor.get_status_output_port().Eval(*context), VectorXd::Zero(2));
  EXPECT_FALSE(sensor.HasDirectFeedthrough(0, 0));
  EXPECT_FALSE(sensor.HasDirectFeedthrough(0, 1));
  EXPECT_EQ(sensor.delay_samples(), 0);
}

TEST(StateSensorTest, WhiteNoisesAndRateBiasHaveTheirSigmas) {
  StateSensorParams p;
  p.sigma_position_drift_m = 0.0;  // white position alone (the drift has its own test)
  const StateSensor sensor(p);
  const SensorRun run = RunSensor(p, 100.0);
  ASSERT_EQ(run.measured.size(), 20000u);
  std::vector<double> ep[3], ev[3], ew[3], eq[3];
  double sum_angle2 = 0;
  for (size_t k = 0; k < run.measured.size(); ++k) {
    const VectorXd& m = run.measured[k];
    const VectorXd x = TruthSource::Value(static_cast<long long>(k));
    ASSERT_TRUE(m.allFinite());
    const Quaterniond qm = Quat(m), q = Quat(x);
    EXPECT_NEAR(qm.norm(), 1.0, 1e-14) << k;
    EXPECT_GT(qm.w() * q.w(), 0.0) << k;  // the truth's sign kept
    // The error rotation in B: q^-1 (x) q_meas = exp(delta).
    const Quaterniond dq = q.conjugate() * qm;
    const Eigen::AngleAxisd aa(dq);
    const Vector3d delta = aa.angle() <= kPi ? Vector3d(aa.angle() * aa.axis())
                                               : Vector3d((aa.angle() - 2 * kPi) * aa.axis());
    sum_angle2 += delta.squaredNorm();
    for (int i = 0; i < 3; ++i) {
      ep[i].push_back(m[i] - x[i]);
      ev[i].push_back(m[7 + i] - x[7 + i]);
      ew[i].push_back(m[10 + i] - x[10 + i] - sensor.rate_bias()[i]);
      eq[i].push_back(delta[i]);
    }
  }
  for (int i = 0; i < 3; ++i) {
    ExpectWhite(ep[i], p.sigma_position_m, "position");
    ExpectWhite(ev[i], p.sigma_velocity_m_s, "velocity");
    ExpectWhite(ew[i], p.sigma_rate_rad_s, "rate (bias removed)");
    ExpectWhite(eq[i], p.sigma_attitude_rad, "attitude rotation vector");
  }
  // The rotation angle |delta| is sigma times a chi with 3 degrees of freedom.
  const double rms_angle = std::sqrt(sum_angle2 / run.measured.size());
  EXPECT_NEAR(rms_angle, std::sqrt(3.0) * p.sigma_attitude_rad, 0.03 * std::sqrt(3.0) * p.sigma_attitude_rad);
  EXPECT_GT(sensor.rate_bias().norm(), 0.0);
}

TEST(StateSensorTest, BiasAndDriftStartFromTheirDistributionsOverSeeds) {
  StateSensorParams p;
  p.sigma_position_m = 0.0;
  std::vector<double> bias, drift0;
  for (std::uint64_t seed = 1; seed <= 300; ++seed) {
    p.seed = seed;
    const StateSensor sensor(p);
    for (int i = 0; i < 3; ++i) bias.push_back(sensor.rate_bias()[i]);
    const SensorRun run = RunSensor(p, 0.5 / p.rate_hz + 1e-9);  // one log, of sample 0
    ASSERT_EQ(run.measured.size(), 1u);
    for (int i = 0; i < 3; ++i) drift0.push_back(run.measured[0][i] - TruthSource::Value(0)[i]);
  }
  // 900 draws each: the sample std is within 2.4 % (1 sigma) of the true one.
  const Moments b = MomentsOf(bias), d = MomentsOf(drift0);
  EXPECT_NEAR(b.mean, 0.0, 4.0 * p.sigma_rate_bias_rad_s / 30.0);
  EXPECT_NEAR(b.std, p.sigma_rate_bias_rad_s, 0.1 * p.sigma_rate_bias_rad_s);
  EXPECT_NEAR(d.mean, 0.0, 4.0 * p.sigma_position_drift_m / 30.0);
  EXPECT_NEAR(d.std, p.sigma_position_drift_m, 0.1 * p.sigma_position_drift_m);  // stationary at once
}

/// The drift b_k (sigma_position 0) of every sample, per axis.
std::vector<std::vector<double>> Drift(const StateSensorParams& p, double t_end) {
  const SensorRun run = RunSensor(p, t_end);
  std::vector<std::vector<double>> b(3);
  for (size_t k = 0; k < run.measured.size(); ++k) {
    for (int i = 0; i < 3; ++i) b[i].push_back(run.measured[k][i] - TruthSource::Value(static_cast<long long>(k))[i]);
  }
  return b;
}

TEST(StateSensorTest, PositionDriftIsFirstOrderGaussMarkov) {
  StateSensorParams p;
  p.sigma_position_m = 0.0;
  p.position_drift_time_s = 0.05;  // 10 samples: 2000 correlation times in 100 s
  const double a = std::exp(-1.0 / (p.rate_hz * p.position_drift_time_s)), sigma = p.sigma_position_drift_m;
  const auto b = Drift(p, 100.0);
  ASSERT_EQ(b[0].size(), 20000u);
  double s01 = 0, s00 = 0, sum = 0;
  for (int i = 0; i < 3; ++i) {
    for (size_t k = 1; k < b[i].size(); ++k) {
      s01 += b[i][k] * b[i][k - 1];
      s00 += b[i][k - 1] * b[i][k - 1];
      sum += b[i][k];
    }
  }
  const double n = 3.0 * (b[0].size() - 1);
  // Lag-1 autocorrelation (known zero mean): its estimate's 1 sigma is sqrt((1 - a^2) / n) = 0.0017.
  EXPECT_NEAR(s01 / s00, a, 0.01);
  // Stationary std: the variance estimate's relative 1 sigma is sqrt((1 + a^2) / (1 - a^2) / 2n) = 0.9 %.
  EXPECT_NEAR(std::sqrt(s00 / n), sigma, 0.03 * sigma);
  // The mean of an AR(1): 1 sigma = sigma sqrt((1 + a) / (1 - a) / n).
  EXPECT_NEAR(sum / n, 0.0, 4.0 * sigma * std::sqrt((1 + a) / (1 - a) / n));
}

TEST(StateSensorTest, DefaultDriftHasTheExactDiscretization) {
  StateSensorParams p;
  p.sigma_position_m = 0.0;  // tau = 5 s: only 20 correlation times, so test the recursion itself
  const double a = std::exp(-1.0 / (p.rate_hz * p.position_drift_time_s)), sigma = p.sigma_position_drift_m;
  const auto b = Drift(p, 100.0);
  std::vector<double> innovations;
  double s01 = 0, s00 = 0;
  for (int i = 0; i < 3; ++i) {
    for (size_t k = 1; k < b[i].size(); ++k) {
      innovations.push_back(b[i][k] - a * b[i][k - 1]);
      s01 += b[i][k] * b[i][k - 1];
      s00 += b[i][k - 1] * b[i][k - 1];
    }
  }
  // b_k - a b_k-1 is white with sigma sqrt(1 - a^2), uncorrelated with b_k-1.
  ExpectWhite(innovations, sigma * std::sqrt(1.0 - a * a), "drift innovation");
  EXPECT_NEAR(s01 / s00, a, 0.002);  // 0.999
}

TEST(StateSensorTest, SameSeedSameOutputDifferentSeedDifferent) {
  StateSensorParams p;
  const SensorRun a = RunSensor(p, 1.0), b = RunSensor(p, 1.0);
  p.seed = 2;
  const SensorRun c = RunSensor(p, 1.0);
  ASSERT_EQ(a.measured.size(), 200u);
  int differ = 0, entries = 0;
  for (size_t k = 0; k < a.measured.size(); ++k) {
    EXPECT_EQ(a.measured[k], b.measured[k]) << k;
    for (int r = 0; r < 13; ++r, ++entries) differ += a.measured[k][r] != c.measured[k][r];
  }
  EXPECT_EQ(differ, entries);
}

TEST(StateSensorTest, DelayShiftsByWholeSamples) {
  StateSensorParams p;
  const SensorRun now = RunSensor(p, 1.0);
  p.delay_s = 0.015;  // 3 samples at 200 Hz
  EXPECT_EQ(StateSensor(p).delay_samples(), 3);
  const SensorRun late = RunSensor(p, 1.0);
  ASSERT_EQ(late.measured.size(), now.measured.size());
  for (size_t k = 0; k < late.measured.size(); ++k) {
    // The measurement of sample k - 3, noise and all (or the first one before).
    EXPECT_EQ(late.measured[k], now.measured[k < 3 ? 0 : k - 3]) << k;
    EXPECT_EQ(late.status[k], now.status[k]) << k;
  }
}

TEST(StateSensorTest, BadParametersAreNamed) {
  StateSensorParams p;
  p.delay_s = 0.0075;  // 1.5 samples at 200 Hz
  EXPECT_MESSAGE(StateSensor{p}, "StateSensor", "delay_s", "whole number of samples");
  p = StateSensorParams{};
  p.rate_hz = 0.0;
  EXPECT_MESSAGE(StateSensor{p}, "rate_hz", "positive");
  p = StateSensorParams{};
  p.position_drift_time_s = 0.0;
  EXPECT_MESSAGE(StateSensor{p}, "position_drift_time_s", "positive");
  auto check = [](double StateSensorParams::*field, const char* name) {
    StateSensorParams q;
    q.*field = -1.0;
    EXPECT_MESSAGE(StateSensor{q}, name, ">= 0");
    q.*field = std::nan("");
    EXPECT_MESSAGE(StateSensor{q}, name);
  };
  check(&StateSensorParams::sigma_position_m, "sigma_position_m");
  check(&StateSensorParams::sigma_position_drift_m, "sigma_position_drift_m");
  check(&StateSensorParams::sigma_velocity_m_s, "sigma_velocity_m_s");
  check(&StateSensorParams::sigma_attitude_rad, "sigma_attitude_rad");
  check(&StateSensorParams::sigma_rate_rad_s, "sigma_rate_rad_s");
  check(&StateSensorParams::sigma_rate_bias_rad_s, "sigma_rate_bias_rad_s");
}

TEST(StateSensorTest, NonFiniteInputIsHeldAndCounted) {
  const StateSensorParams p;
  const std::set<long long> bad = {0, 10, 11, 12, 13, 14}, zero_q = {20};
  const SensorRun run = RunSensor(p, 0.2, 1, 0.5, bad, zero_q);
  const SensorRun clean = RunSensor(p, 0.2);
  ASSERT_EQ(run.measured.size(), 40u);
  double rejected = 0;
  for (size_t k = 0; k < run.measured.size(); ++k) {
    const long long j = static_cast<long long>(k);
    ASSERT_TRUE(run.measured[k].allFinite()) << k;
    if (bad.count(j) || zero_q.count(j)) ++rejected;
    EXPECT_EQ(run.status[k][0], static_cast<double>(k + 1)) << k;
    EXPECT_EQ(run.status[k][1], rejected) << k;
    if (k == 0) {
      EXPECT_EQ(run.measured[k], VectorXd::Zero(BodyState::kSize));  // nothing to hold yet
    } else if (bad.count(j) || zero_q.count(j)) {
      EXPECT_EQ(run.measured[k], run.measured[k - 1]) << k;  // held
    } else {
      EXPECT_EQ(run.measured[k], clean.measured[k]) << k;  // same errors as without the bad samples
    }
  }
  EXPECT_EQ(rejected, 7.0);
}

}  // namespace
}  // namespace spinner::systems
