#include "spinner/systems/sensors/state_sensor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/sensors/noise.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::systems {

using vehicle::BodyState;

namespace {

constexpr int kN = BodyState::kSize;
// Noise channels of one sample (counter = kChannels k + channel).
constexpr int kChPosition = 0, kChDrift = 3, kChVelocity = 6, kChAttitude = 9, kChRate = 12, kChannels = 15;

[[noreturn]] void Invalid(const char* name, const std::string& why, double value) {
  std::ostringstream os;
  os << "StateSensor: parameter " << name << " " << why << ", got " << value;
  throw std::invalid_argument(os.str());
}

void CheckSigma(const char* name, double value) {
  if (!(std::isfinite(value) && value >= 0.0)) Invalid(name, "must be >= 0 and finite", value);
}

}  // namespace

// Discrete state: a ring of D + 1 measurements (13 each), then the drift b
// (3), then [samples taken, rejected].
StateSensor::StateSensor(const StateSensorParams& params) : params_(params) {
  const StateSensorParams& p = params_;
  if (!(std::isfinite(p.rate_hz) && p.rate_hz > 0.0)) Invalid("rate_hz", "must be positive", p.rate_hz);
  if (!(std::isfinite(p.delay_s) && p.delay_s >= 0.0)) Invalid("delay_s", "must be >= 0", p.delay_s);
  const double d = p.delay_s * p.rate_hz;
  if (std::abs(d - std::round(d)) > 1e-9 * std::max(1.0, d) || d > 100000) {
    Invalid("delay_s", "must be a whole number of samples (1 / rate_hz = " + std::to_string(1.0 / p.rate_hz) + " s)",
            p.delay_s);
  }
  delay_samples_ = static_cast<int>(std::lround(d));
  CheckSigma("sigma_position_m", p.sigma_position_m);
  CheckSigma("sigma_position_drift_m", p.sigma_position_drift_m);
  if (!(std::isfinite(p.position_drift_time_s) && p.position_drift_time_s > 0.0)) {
    Invalid("position_drift_time_s", "must be positive", p.position_drift_time_s);
  }
  CheckSigma("sigma_velocity_m_s", p.sigma_velocity_m_s);
  CheckSigma("sigma_attitude_rad", p.sigma_attitude_rad);
  CheckSigma("sigma_rate_rad_s", p.sigma_rate_rad_s);
  CheckSigma("sigma_rate_bias_rad_s", p.sigma_rate_bias_rad_s);
  key_ = StreamKey(p.seed, 0x53544154450001ull);
  const std::uint64_t key_once = StreamKey(p.seed, 0x53544154450002ull);
  for (int i = 0; i < 3; ++i) {
    rate_bias_[i] = p.sigma_rate_bias_rad_s * GaussianFromBits(RandomBits(key_once, static_cast<std::uint64_t>(i)));
  }
  DeclareVectorInputPort("state", kN);
  DeclareVectorOutputPort("state_measured", kN, &StateSensor::CalcStateMeasured, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("status", 2, &StateSensor::CalcStatus, OutputDependence::kStateOnly);
  DeclareDiscreteState(Eigen::VectorXd::Zero(kN * (delay_samples_ + 1) + 3 + 2));
  DeclarePeriodicDiscreteUpdateEvent(1.0 / p.rate_hz, 0.0, &StateSensor::Sample);
}

void StateSensor::Sample(const Context& context, DiscreteValues* next) const {
  const StateSensorParams& p = params_;
  const int slots = delay_samples_ + 1, kB = kN * slots, kTaken = kB + 3, kRejected = kB + 4;
  const Eigen::VectorXd& x = get_input_port(0).Eval(context);
  const std::uint64_t k = static_cast<std::uint64_t>(std::max(0LL, std::llround(context.get_time() * p.rate_hz)));
  Eigen::VectorXd& s = next->get_mutable_vector(0);
  const long long taken = static_cast<long long>(s[kTaken]);
  const int slot = static_cast<int>(taken % slots);
  auto gauss = [&](int channel) {
    return GaussianFromBits(RandomBits(key_, k * kChannels + static_cast<std::uint64_t>(channel)));
  };

  // The drift, input or not: stationary at the first sample, then the exact AR(1).
  const double a = std::exp(-1.0 / (p.rate_hz * p.position_drift_time_s));
  const double innovation = p.sigma_position_drift_m * (taken == 0 ? 1.0 : std::sqrt(1.0 - a * a));
  for (int i = 0; i < 3; ++i) {
    const double previous = taken == 0 ? 0.0 : a * s[kB + i];
    s[kB + i] = previous + innovation * gauss(kChDrift + i);
  }

  const Eigen::Vector4d q_in = BodyState::QuaternionCoeffs(x);
  Eigen::Matrix<double, kN, 1> m;
  bool valid = x.allFinite() && q_in.norm() >= 1e-9;
  if (valid) {
    for (int i = 0; i < 3; ++i) {
      BodyState::Position(m)[i] =
          BodyState::Position(x)[i] + p.sigma_position_m * gauss(kChPosition + i) + s[kB + i];
      BodyState::Velocity(m)[i] =
          BodyState::Velocity(x)[i] + p.sigma_velocity_m_s * gauss(kChVelocity + i);
      BodyState::AngularVelocity(m)[i] = BodyState::AngularVelocity(x)[i] + rate_bias_[i] +
                                         p.sigma_rate_rad_s * gauss(kChRate + i);
    }
    const Eigen::Vector3d delta(p.sigma_attitude_rad * gauss(kChAttitude + 0),
                                p.sigma_attitude_rad * gauss(kChAttitude + 1),
                                p.sigma_attitude_rad * gauss(kChAttitude + 2));
    const double angle = delta.norm();
    if (angle == 0.0) {
      BodyState::QuaternionCoeffs(m) = q_in;  // bit for bit: no renormalization
    } else {
      // sin(angle / 2) / angle, by its series below 1e-4 rad (error < 1e-18).
      const double half_sinc = angle < 1e-4 ? 0.5 - angle * angle / 48.0 : std::sin(0.5 * angle) / angle;
      const Eigen::Quaterniond dq(std::cos(0.5 * angle), half_sinc * delta.x(), half_sinc * delta.y(),
                                  half_sinc * delta.z());
      const Eigen::Quaterniond q(q_in[0], q_in[1], q_in[2], q_in[3]);
      Eigen::Quaterniond qm = (q * dq).normalized();
      if (qm.w() * q.w() < 0.0) qm.coeffs() = -qm.coeffs();
      BodyState::SetAttitude(m, qm);
    }
    valid = m.allFinite();  // a finite but huge input could overflow
  }
  if (valid) {
    s.segment(slot * kN, kN) = m;
  } else if (taken > 0) {
    // Rejected: the previous measurement again.
    const int newest = static_cast<int>((taken - 1) % slots);
    s.segment(slot * kN, kN) = s.segment(newest * kN, kN).eval();
  } else {
    s.segment(slot * kN, kN).setZero();  // none yet: zero, as before the first sample
  }
  if (!valid) s[kRejected] += 1.0;
  s[kTaken] = static_cast<double>(taken + 1);
}

void StateSensor::CalcStateMeasured(const Context& context, Eigen::VectorXd* y) const {
  const int slots = delay_samples_ + 1;
  const Eigen::VectorXd& s = context.get_discrete_state(0);
  const long long taken = static_cast<long long>(s[kN * slots + 3]);
  // The newest sample is taken - 1; the output is D older, or the first one.
  const long long wanted = std::max(0LL, taken - 1 - delay_samples_);
  *y = s.segment(static_cast<int>(wanted % slots) * kN, kN);
}

void StateSensor::CalcStatus(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).tail<2>();
}

}  // namespace spinner::systems
