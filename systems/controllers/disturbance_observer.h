#pragma once
/// @file
/// DisturbanceObserver: the acceleration that the NMPC's model (Eq. 2) does not explain --
/// wind, the fan's jet, thrust and drag mismatch -- estimated from the accelerometer and the
/// measured rotor speeds, for the NMPC to predict with (nmpc_model.h). It is the
/// translational half of incremental dynamic inversion (Tal and Karaman 2020, which the
/// paper's INDI follows): what the model misses is measured instead of integrated from
/// position errors, so a steady push is cancelled without a steady offset.
///
/// @code
///                                       +----------------------+
///   state [13] p, q_WB, v_W, w_B  ----->|                      |
///   specific_force [3] m/s^2, B  ------>| DisturbanceObserver  |---> disturbance [3] m/s^2, W
///     (accelerometer at the CoM)        |                      |---> status [2]: updates, rejected
///   rpm_meas [3] rev/min  ------------->|                      |
///                                       +----------------------+
/// @endcode
/// Every 1 / rate_hz (a periodic discrete update at t_k = k / rate_hz), with R = R(q):
/// @code
///   T     = k_t sum rpm_i^2                                 (Eq. 5)
///   d_raw = R s - (T R e_z - R D R^T v) / m                 (measured minus modelled, gravity cancels)
///   d     <- d + alpha (d_raw - d),  alpha = 1 - exp(-2 pi f_c / rate_hz)   (first-order low pass)
///   d     <- d * min(1, max_accel / |d|)
/// @endcode
/// with m, D and k_t those of the vehicle::VehicleModel it is given. A non-finite input (or
/// |q| < 0.5) holds d and counts the sample as rejected. Outputs depend
/// on state only, so the block closes no algebraic loop. It starts at d = 0.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::systems {

class DiscreteValues;

struct DisturbanceObserverParams {
  double rate_hz = 200.0;                       ///< the IMU's rate
  double cutoff_hz = 1.0;                       ///< f_c: below the accelerometer's noise, above gusts' rise
  double max_accel_m_s2 = 5.0;                  ///< |d| limit
};

/// Throws std::invalid_argument "DisturbanceObserverParams: <field> ..." naming the field.
void ValidateDisturbanceObserverParams(const DisturbanceObserverParams& params);

class DisturbanceObserver final : public LeafSystem {
 public:
  /// @throws std::invalid_argument as ValidateVehicleModel and
  /// ValidateDisturbanceObserverParams.
  explicit DisturbanceObserver(const vehicle::VehicleModel& model,
                               const DisturbanceObserverParams& params = {});

  const vehicle::VehicleModel& model() const { return model_; }
  const DisturbanceObserverParams& params() const { return params_; }
  /// d_raw of the file comment (no filter), for tests.
  Eigen::Vector3d CalcRawDisturbance(const Eigen::VectorXd& state, const Eigen::Vector3d& specific_force,
                                     const Eigen::Vector3d& rpm) const;

  const InputPort& get_state_input_port() const { return get_input_port(0); }
  const InputPort& get_specific_force_input_port() const { return get_input_port(1); }
  const InputPort& get_rpm_meas_input_port() const { return get_input_port(2); }
  const OutputPort& get_disturbance_output_port() const { return get_output_port(0); }
  const OutputPort& get_status_output_port() const { return get_output_port(1); }

 private:
  void Update(const Context& context, DiscreteValues* next) const;
  void CalcDisturbance(const Context& context, Eigen::VectorXd* y) const;
  void CalcStatus(const Context& context, Eigen::VectorXd* y) const;

  vehicle::VehicleModel model_;
  DisturbanceObserverParams params_;
  double alpha_ = 0.0;
};

}  // namespace spinner::systems
