#pragma once
/// @file
/// Indi: the incremental nonlinear dynamic inversion layer of the paper's
/// controller (Section III-B, Eqs. 12-14), between the NMPC and the motors.
///
/// @code
///                                 +------+
///   thrusts_ref [3] N  ---------->|      |---> rpm_cmd [3] rev/min   (held between updates)
///   wdot_ref    [3] rad/s^2, B -->| Indi |
///   gyro        [3] rad/s, B  --->|      |---> status [3]: updates, rejected, saturated
///   rpm_meas    [3] rev/min  ---->|      |       (counts since the start)
///                                 +------+
/// @endcode
/// thrusts_ref and wdot_ref are the NMPC's outputs: its rotor thrusts u_ref
/// (only their sum, the collective T = u0 + u1 + u2, is used) and the body
/// angular acceleration its model predicts for them. Both outputs depend on the
/// discrete state only, so the block breaks algebraic loops. wdot_ref[2] is
/// read (and checked for NaN) but unused: yaw is not controllable (below).
///
/// Every period h = 1 / update_rate_hz (a periodic discrete update at
/// t_k = k h, k >= 0; default 500 Hz, at least the paper's 200 Hz), for the
/// roll and pitch axes a = x, y:
/// @code
///   if any input is not finite: hold rpm_cmd, ++rejected, leave the filters; done.
///   u_m    = k_t rpm_meas^2                         measured rotor thrusts, N (Eq. 5)
///   tau_m  = [y_i; -x_i] . u_m                      measured roll/pitch torque (rows 2-3 of M_t)
///   w_f    = H(gyro_xy)                             filtered body rates
///   wdot_f = (w_f - w_f,prev) / h                   backward difference of the filtered rates
///   tau_f  = H(tau_m)                               the same filter, so tau_f and wdot_f are
///                                                   delayed alike (H D = D H: this is also H
///                                                   applied to the raw difference of the gyro)
///   tau_d  = tau_f + J_aa (wdot_ref - wdot_f)       (Eq. 13, J diagonal)
///   u      = Allocate(T = sum(thrusts_ref), tau_d)  (Eq. 14, below)
///   rpm_cmd = clamp(sqrt(u / k_t), min_rpm, max_rpm)
/// @endcode
/// On the first valid sample both filters start at steady state on it
/// (w_f = w_f,prev = gyro, tau_f = tau_m), so wdot_f starts at 0 and there is
/// no start-up transient. Before the first update rpm_cmd = min_rpm.
///
/// The filter H is a second-order low pass, H(s) = w^2 / (s^2 + 2 zeta w s + w^2),
/// w = 2 pi filter_cutoff_hz, discretized by the bilinear (Tustin) transform
/// with pre-warping at w (K = w / tan(w h / 2), s = K (1 - z^-1) / (1 + z^-1)):
/// @code
///   a0 = K^2 + 2 zeta w K + w^2
///   b  = [w^2, 2 w^2, w^2] / a0,   a = [1, (2 w^2 - 2 K^2) / a0, (K^2 - 2 zeta w K + w^2) / a0]
///   y = b0 x + s1;  s1 <- b1 x - a1 y + s2;  s2 <- b2 x - a2 y     (transposed direct form II)
/// @endcode
/// Its DC gain is exactly 1 (sum b = sum a).
///
/// Allocation and the yaw row. M_t (Eq. 5) has four rows (T, tau_x, tau_y,
/// tau_z) but only three inputs. The rows T, tau_x, tau_y form the invertible
/// 3x3 M = [1 1 1; y_0 y_1 y_2; -x_0 -x_1 -x_2]; once they are met, the three
/// thrusts are fixed and tau_z = k_y (-u0 + u1 + u2) follows (about k_y T / 3
/// in hover, balanced by the plates' aerodynamic yaw damping while the vehicle
/// spins). So the yaw row is dropped rather than least-squared (the paper's
/// Moore-Penrose inverse of the 4x3 M_t would trade roll/pitch and collective
/// accuracy for a yaw torque that cannot be held): u = M^-1 [T; tau_d]
/// reproduces T, tau_x, tau_y exactly when no rotor saturates.
///
/// Saturation (thrust priority, tilt direction kept), with u_min = k_t min_rpm^2,
/// u_max = k_t max_rpm^2 and c = M^-1 [1; 0; 0] (every c_i > 0: the centre of
/// mass lies inside the rotor triangle, checked):
/// @code
///   T' = clamp(T, max_i u_min / c_i, min_i u_max / c_i)   // the collective the rotors can give
///                                                         // with zero torque; = T when possible
///   a = T' c,  b = M^-1 [0; tau_d]
///   s = the largest s in [0, 1] with u_min <= a + s b <= u_max   // scale tilt torque down
///   u = clamp(a + s b, u_min, u_max)                               // (only rounding is clamped)
///   saturated = (T' != T or s < 1)
/// @endcode
/// So the collective is kept whenever it is feasible at all, and the
/// roll/pitch torque keeps its direction and loses only magnitude.

#include <cstdint>

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::systems {

class DiscreteValues;

struct IndiParams {
  double update_rate_hz = 500.0;   ///< >= 200 Hz (the paper's rate)
  /// true: a periodic update at update_rate_hz. false: no event of its own -- the owner calls
  /// Update() on each new gyro sample (event-driven, as a flight controller's rate loop runs on
  /// its gyro), which must then arrive at update_rate_hz (the filters' rate).
  bool periodic = true;
  double filter_cutoff_hz = 30.0;  ///< H's natural frequency; below update_rate_hz / 2
  double filter_damping = 0.7;     ///< zeta
};

/// Throws std::invalid_argument "IndiParams: <field> must be ..., got <value>"
/// unless every value is finite, update_rate_hz >= 200, 0 < filter_cutoff_hz <
/// update_rate_hz / 2 and filter_damping positive.
void ValidateIndiParams(const IndiParams& params);

/// Coefficients of the discrete filter H (see the file comment); a0 = 1.
struct LowPassCoefficients {
  double b0 = 1, b1 = 0, b2 = 0, a1 = 0, a2 = 0;
};
/// Tustin with pre-warping at the cutoff. Arguments as IndiParams (validated by it).
LowPassCoefficients CalcTustinLowPass(double cutoff_hz, double damping, double rate_hz);
/// One step of H on input x with state (s1, s2); returns y.
double StepLowPass(const LowPassCoefficients& c, double x, double* s1, double* s2);

class Indi final : public LeafSystem {
 public:
  /// J, M, k_t and the rpm limits are `model`'s (which must have its centre of mass inside the
  /// rotor triangle, c > 0: ValidateVehicleModel). @throws std::invalid_argument as
  /// ValidateVehicleModel and ValidateIndiParams.
  explicit Indi(const vehicle::VehicleModel& model, const IndiParams& params = {});

  const vehicle::VehicleModel& model() const { return model_; }
  const IndiParams& params() const { return params_; }
  double period_s() const { return 1.0 / params_.update_rate_hz; }
  const LowPassCoefficients& filter() const { return filter_; }
  /// M = rows T, tau_x, tau_y of Eq. 5.
  const Eigen::Matrix3d& allocation_matrix() const { return allocation_; }

  const InputPort& get_thrusts_ref_input_port() const { return get_input_port(0); }
  const InputPort& get_wdot_ref_input_port() const { return get_input_port(1); }
  const InputPort& get_gyro_input_port() const { return get_input_port(2); }
  const InputPort& get_rpm_meas_input_port() const { return get_input_port(3); }
  const OutputPort& get_rpm_cmd_output_port() const { return get_output_port(0); }
  const OutputPort& get_status_output_port() const { return get_output_port(1); }

  struct Allocation {
    Eigen::Vector3d thrust_n = Eigen::Vector3d::Zero();  ///< u, within [u_min, u_max]
    double collective_n = 0;  ///< T' (= sum u)
    double torque_scale = 1;  ///< s
    bool saturated = false;
  };
  /// The allocation with saturation of the file comment. Inputs must be finite.
  Allocation Allocate(double collective_n, const Eigen::Vector2d& tau_xy_n_m) const;

  /// The last update's internals, read from `context` (this block's own).
  struct Diagnostics {
    std::int64_t updates = 0, rejected = 0, saturated = 0;
    Eigen::Vector2d wdot_f = Eigen::Vector2d::Zero();  ///< rad/s^2, B x, y
    Eigen::Vector2d tau_f = Eigen::Vector2d::Zero();   ///< N m
    Eigen::Vector2d tau_d = Eigen::Vector2d::Zero();   ///< N m
    Eigen::Vector3d thrust_cmd_n = Eigen::Vector3d::Zero();
  };
  Diagnostics GetDiagnostics(const Context& context) const;

  /// The update (the periodic event's, or the owner's with periodic = false).
  void Update(const Context& context, DiscreteValues* next) const;

 private:
  void CalcRpm(const Context& context, Eigen::VectorXd* y) const;
  void CalcStatus(const Context& context, Eigen::VectorXd* y) const;

  vehicle::VehicleModel model_;
  IndiParams params_;
  LowPassCoefficients filter_;
  Eigen::Matrix3d allocation_;
  Eigen::Matrix3d allocation_inverse_;
  Eigen::Vector3d collective_direction_;  ///< c = M^-1 [1; 0; 0]
  double u_min_n_ = 0, u_max_n_ = 0;
};

}  // namespace spinner::systems
