#include "spinner/systems/sensors/rpm_sensor.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/sensors/noise.h"

namespace spinner::systems {
namespace {

[[noreturn]] void Invalid(const char* name, const std::string& why, double value) {
  std::ostringstream os;
  os << "RpmSensor: parameter " << name << " " << why << ", got " << value;
  throw std::invalid_argument(os.str());
}

}  // namespace

// Discrete state: a ring of D + 1 measurements (n each), then [samples taken].
RpmSensor::RpmSensor(const RpmSensorParams& params) : params_(params) {
  const RpmSensorParams& p = params_;
  if (p.num_rotors < 1) Invalid("num_rotors", "must be >= 1", p.num_rotors);
  if (!(std::isfinite(p.rate_hz) && p.rate_hz > 0.0)) Invalid("rate_hz", "must be positive", p.rate_hz);
  if (!(std::isfinite(p.delay_s) && p.delay_s >= 0.0)) Invalid("delay_s", "must be >= 0", p.delay_s);
  const double d = p.delay_s * p.rate_hz;
  if (std::abs(d - std::round(d)) > 1e-9 * std::max(1.0, d) || d > 100000) {
    Invalid("delay_s", "must be a whole number of samples (1 / rate_hz = " + std::to_string(1.0 / p.rate_hz) + " s)",
            p.delay_s);
  }
  delay_samples_ = static_cast<int>(std::lround(d));
  if (!(std::isfinite(p.noise_rpm) && p.noise_rpm >= 0.0)) Invalid("noise_rpm", "must be >= 0", p.noise_rpm);
  if (!(std::isfinite(p.quantum_rpm) && p.quantum_rpm >= 0.0)) Invalid("quantum_rpm", "must be >= 0", p.quantum_rpm);
  key_ = StreamKey(p.seed, 0x52504D0001ull);
  DeclareVectorInputPort("rpm", p.num_rotors);
  DeclareVectorOutputPort("rpm_measured", p.num_rotors, &RpmSensor::CalcOutput, OutputDependence::kStateOnly);
  DeclareDiscreteState(Eigen::VectorXd::Zero(p.num_rotors * (delay_samples_ + 1) + 1));
  DeclarePeriodicDiscreteUpdateEvent(1.0 / p.rate_hz, 0.0, &RpmSensor::Sample);
}

void RpmSensor::Sample(const Context& context, DiscreteValues* next) const {
  const RpmSensorParams& p = params_;
  const int n = p.num_rotors, slots = delay_samples_ + 1;
  const Eigen::VectorXd& rpm = get_input_port(0).Eval(context);
  const std::uint64_t k = static_cast<std::uint64_t>(std::max(0LL, std::llround(context.get_time() * p.rate_hz)));
  Eigen::VectorXd& x = next->get_mutable_vector(0);
  const double taken = x[n * slots];
  const int slot = static_cast<int>(static_cast<long long>(taken) % slots);
  for (int i = 0; i < n; ++i) {
    double m = rpm[i] + p.noise_rpm * GaussianFromBits(RandomBits(key_, k * static_cast<std::uint64_t>(n) + static_cast<std::uint64_t>(i)));
    if (p.quantum_rpm > 0.0) m = p.quantum_rpm * std::round(m / p.quantum_rpm);
    x[slot * n + i] = std::max(0.0, m);
  }
  x[n * slots] = taken + 1.0;
}

void RpmSensor::CalcOutput(const Context& context, Eigen::VectorXd* y) const {
  const int n = params_.num_rotors, slots = delay_samples_ + 1;
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  const long long taken = static_cast<long long>(x[n * slots]);
  // The newest sample is taken - 1; the output is D older, or the first one.
  const long long wanted = std::max(0LL, taken - 1 - delay_samples_);
  const int slot = static_cast<int>(wanted % slots);
  *y = x.segment(slot * n, n);
}

}  // namespace spinner::systems
