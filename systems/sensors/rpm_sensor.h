#pragma once
/// @file
/// RpmSensor: the ESCs' telemetry of the rotor speeds -- sampled, noisy,
/// quantized and late.
///
/// @code
///                          +-----------+
///   rpm [n] rev/min  ----->| RpmSensor |---> rpm_measured [n] rev/min
///                          +-----------+
/// @endcode
/// At t_k = k / rate_hz each rotor's speed is sampled and measured as
///   m_k = max(0, quantum round((rpm(t_k) + sigma w_k) / quantum))
/// (w_k ~ N(0, 1), counter-based on (seed, k, rotor); quantum 0: none), and
/// the output from t_k on is m_{k-D}, the measurement D = delay_s * rate_hz
/// samples old (D must be a whole number): the telemetry's transport delay.
/// Before D samples exist the output is the first measurement (zero before
/// any). The output depends on state only (no direct feedthrough), so the
/// sensor closes the INDI loop without an algebraic loop.

#include <cstdint>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

struct RpmSensorParams {
  int num_rotors = 3;
  double rate_hz = 500.0;     ///< telemetry rate
  double delay_s = 0.004;     ///< transport delay, a whole number of samples
  double noise_rpm = 15.0;    ///< 1 sigma
  double quantum_rpm = 10.0;  ///< reported resolution
  std::uint64_t seed = 1;
};

class RpmSensor final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming the parameter if it is out of range.
  explicit RpmSensor(const RpmSensorParams& params = {});

  const RpmSensorParams& params() const { return params_; }
  int delay_samples() const { return delay_samples_; }
  const InputPort& get_rpm_input_port() const { return get_input_port(0); }
  const OutputPort& get_rpm_measured_output_port() const { return get_output_port(0); }

 private:
  void Sample(const Context& context, DiscreteValues* next) const;
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;

  RpmSensorParams params_;
  int delay_samples_ = 0;
  std::uint64_t key_ = 0;
};

}  // namespace spinner::systems
