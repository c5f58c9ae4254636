#pragma once
/// @file
/// StateSensor: the plant's state through a state estimator's typical errors
/// -- the stand-in for an estimator's output, for studies that fly without
/// the LiDAR-inertial odometry (FlightStackParams::Estimator::kExternal).
///
/// @code
///                                              +-------------+
///   state [13]  p_W (m), q_WB (w,x,y,z),   --->|             |---> state_measured [13] same layout
///               v_W (m/s), w_B (rad/s)         | StateSensor |
///                                              |             |---> status [2] (samples, rejected)
///                                              +-------------+
/// @endcode
/// The input has SpinnerPlant's `state` layout, and so has the output.
///
/// At t_k = k / rate_hz (k >= 0; by default 200 Hz, what a LIO/EKF
/// publishes), with dt = 1 / rate_hz and a = exp(-dt / position_drift_time_s):
/// @code
///   b_k      = a b_k-1 + sigma_drift sqrt(1 - a^2) n_k,  b_0 = sigma_drift n_0
///                                                    (first-order Gauss-Markov
///                                                     drift, stationary from the start)
///   p_meas   = p + sigma_position e_p,k + b_k
///   q_meas   = normalize(q (x) exp(delta_k)),  delta_k = sigma_attitude e_q,k   (body frame)
///              exp(delta) = (cos(|delta| / 2), sin(|delta| / 2) delta / |delta|)
///              then q_meas <- -q_meas if its w has the opposite sign of q's
///   v_meas   = v + sigma_velocity e_v,k
///   w_meas   = w + b_w + sigma_rate e_w,k
/// @endcode
/// n_k, e_*,k ~ N(0, I_3), independent per axis and sample, counter-based on
/// (seed, k, channel) (noise.h); the rate bias b_w ~ N(0, sigma_rate_bias^2 I)
/// is drawn once per axis from the seed (rate_bias()). So a seed is one
/// stream, the same on every run and platform. The drift's recursion advances
/// at every sample (it assumes consecutive samples, dt apart). With
/// delta_k = 0 (sigma_attitude_rad = 0) q is passed through bit for bit, not
/// renormalized: with every sigma 0 the output is the truth exactly.
///
/// The output from t_k on is the measurement m_{k-D}, D = delay_s * rate_hz
/// samples old (a whole number; the estimator's latency); before D samples
/// exist it is the first measurement. Outputs depend on state only (no direct
/// feedthrough) and hold the last sample (a zero-order hold). Before the
/// first sample -- a periodic discrete update at offset 0, so after
/// Simulator::Initialize and before the first AdvanceTo has handled t = 0 --
/// both outputs are zero (the quaternion too, which is no rotation).
///
/// Bad input. The block never manufactures a NaN (nor passes one on): a
/// sample whose input has a non-finite value, a quaternion of norm below 1e-9
/// (not an attitude), or a value so large that its measurement overflows is
/// rejected: its measurement is the previous one (zero if none), and it is
/// counted in status = (samples taken, rejected among them). The drift still
/// advances, so the error stream does not depend on the input.

#include <cstdint>

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

struct StateSensorParams {
  double rate_hz = 200.0;                ///< output rate of the estimator
  double delay_s = 0.0;                  ///< latency, a whole number of samples
  double sigma_position_m = 0.01;        ///< white, 1 sigma per axis
  double sigma_position_drift_m = 0.02;  ///< Gauss-Markov drift's stationary 1 sigma per axis
  double position_drift_time_s = 5.0;    ///< its correlation time tau (> 0)
  double sigma_velocity_m_s = 0.02;      ///< white, 1 sigma per axis
  double sigma_attitude_rad = 0.005236;  ///< 0.3 deg: white body-frame rotation, 1 sigma per axis
  double sigma_rate_rad_s = 0.005;       ///< white, 1 sigma per axis
  double sigma_rate_bias_rad_s = 0.002;  ///< constant bias, drawn once per axis
  std::uint64_t seed = 1;
};

class StateSensor final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming the parameter if it is out of range
  /// (negative or non-finite sigma, non-positive rate or drift time, a delay
  /// not a whole number of samples).
  explicit StateSensor(const StateSensorParams& params = {});

  const StateSensorParams& params() const { return params_; }
  int delay_samples() const { return delay_samples_; }
  /// The body-rate bias b_w this seed drew (rad/s, per axis of B).
  const Eigen::Vector3d& rate_bias() const { return rate_bias_; }

  const InputPort& get_state_input_port() const { return get_input_port(0); }
  const OutputPort& get_state_measured_output_port() const { return get_output_port(0); }
  const OutputPort& get_status_output_port() const { return get_output_port(1); }

 private:
  void Sample(const Context& context, DiscreteValues* next) const;
  void CalcStateMeasured(const Context& context, Eigen::VectorXd* y) const;
  void CalcStatus(const Context& context, Eigen::VectorXd* y) const;

  StateSensorParams params_;
  int delay_samples_ = 0;
  std::uint64_t key_ = 0;
  Eigen::Vector3d rate_bias_ = Eigen::Vector3d::Zero();
};

}  // namespace spinner::systems
