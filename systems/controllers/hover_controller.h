#pragma once
/// @file
/// HoverController: a simple position/altitude-hold and roll/pitch PD for the
/// spinning tri-rotor, with the 3x3 allocation of Eq. 5. Enough to take off,
/// hover and spin for the plate study; the NMPC + INDI stack replaces it for
/// everything else.
///
/// @code
///                                 +-----------------+
///   state [13]         ---------->|                 |
///     p_W (m), q_WB (w,x,y,z),    | HoverController |---> rpm_cmd [3] rev/min
///     v_W (m/s), w_B (rad/s)      |                 |
///   position_ref [3] m, W ------->|                 |
///                                 +-----------------+
/// @endcode
/// Direct feedthrough from both inputs. Continuous state: the integral of the
/// altitude error (1, m s), so that a thrust model error (the plant's inflow
/// correction, the plates) leaves no steady altitude offset. It integrates only
/// near the set point (|e_z| < integral_band_m) and stops at
/// |k_iz int e_z| = max_integral_accel_m_s2 (anti-windup), so a climb of a
/// metre does not wind it up.
///
/// The law, every evaluation (e = position_ref - p, R = R_WB, z_b = R e_z):
/// @code
///   v_xy* = sat(k_p e_xy, v_max)           a_xy = k_v (v_xy* - v_xy)
///   v_z*  = sat(k_pz e_z, v_climb)         a_z  = k_vz (v_z* - v_z) + k_iz int e_z
///   F = m (a + g e_z), its tilt limited to max_tilt        (desired thrust vector)
///   T = F . z_b                                            (collective, along the body axis)
///   e_B = R^T (z_b x F/|F|)                                (tilt error, body; e_B,z = 0)
///   tau_xy = [J (w_n^2 e_B - 2 zeta w_n w_B) + w_B x J w_B]_xy
///   u = M^-1 [T; tau_x; tau_y],  M = [1 1 1; y_0 y_1 y_2; -x_0 -x_1 -x_2]   (Eq. 5, rows 1-3)
///   rpm = clamp(sqrt(max(u, 0) / k_t), min_rpm, max_rpm)
/// @endcode
/// with m, g, J, M, k_t and the rpm limits those of the vehicle::VehicleModel it is given.
/// The yaw row of Eq. 5 is dropped on purpose. Three rotors give three
/// independent thrusts, and T, tau_x, tau_y use all three, so nothing is left
/// for yaw: tau_z = k_y(-u0 + u1 + u2) follows from the other three (about
/// k_y T / 3 in hover) and the vehicle spins until its aerodynamic yaw damping
/// (the anti-torque plates) balances it. The controller neither commands nor
/// damps the yaw rate; it is written in terms of the tilt of z_b alone (a
/// reduced attitude), which does not depend on the yaw angle, so the spin does
/// not disturb it. The term w_B x J w_B cancels the rigid body's own cross-
/// coupling at the spin rate; the rotors' gyroscopic torque (which the plant
/// has and this model not) is left to the feedback.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::systems {

/// The gains; the vehicle's m, g, J, hubs, k_t and rpm limits come from its
/// vehicle::VehicleModel.
struct HoverControllerParams {
  double position_gain_1_s = 1.0;         ///< k_p
  double velocity_gain_1_s = 2.5;         ///< k_v
  double max_speed_m_s = 1.0;             ///< v_max (horizontal)
  double altitude_gain_1_s = 1.5;         ///< k_pz
  double climb_rate_gain_1_s = 5.0;       ///< k_vz
  double altitude_integral_gain = 1.0;    ///< k_iz, 1/s^3
  double max_climb_rate_m_s = 0.8;        ///< v_climb
  double max_integral_accel_m_s2 = 2.0;   ///< |k_iz int e_z| is held below this
  double integral_band_m = 0.2;           ///< int e_z only grows while |e_z| < this
  double max_tilt_rad = 0.35;
  double attitude_frequency_rad_s = 14.0; ///< w_n
  double attitude_damping = 0.8;          ///< zeta
};

/// Throws std::invalid_argument "HoverControllerParams: <field> ..." unless every value is
/// finite, w_n and zeta, v_max, v_climb, max_tilt (< pi/2) and integral_band_m positive and the
/// other gains >= 0.
void ValidateHoverControllerParams(const HoverControllerParams& params);

class HoverController final : public LeafSystem {
 public:
  /// @throws std::invalid_argument as ValidateVehicleModel and ValidateHoverControllerParams.
  explicit HoverController(const vehicle::VehicleModel& model,
                           const HoverControllerParams& params = {});

  const vehicle::VehicleModel& model() const { return model_; }
  const HoverControllerParams& params() const { return params_; }
  const InputPort& get_state_input_port() const { return get_input_port(0); }
  const InputPort& get_position_ref_input_port() const { return get_input_port(1); }
  const OutputPort& get_rpm_cmd_output_port() const { return get_output_port(0); }

  /// What the law computes, for tests and logs.
  struct Command {
    double thrust_n = 0;                            ///< T
    Eigen::Vector3d torque_n_m = Eigen::Vector3d::Zero();  ///< (tau_x, tau_y, 0), B
    Eigen::Vector3d rotor_thrust_n = Eigen::Vector3d::Zero();  ///< u (before clamping)
    Eigen::Vector3d rpm = Eigen::Vector3d::Zero();  ///< after the limits
  };
  Command CalcCommand(const Context& context) const;

 private:
  void CalcRpm(const Context& context, Eigen::VectorXd* y) const;
  void DoCalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const override;

  vehicle::VehicleModel model_;
  HoverControllerParams params_;
  Eigen::Matrix3d allocation_inverse_;
};

}  // namespace spinner::systems
