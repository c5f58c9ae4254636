#pragma once
/// @file
/// DespunPlatform: a sensor platform P that a motor turns against the body's spin, so that what
/// is mounted on it (the Mid-360 and its IMU, for the campaign "spin vs no spin") keeps its yaw
/// in the world while the body spins -- the field of view of a conventional drone's LiDAR.
///
/// @code
///                                             +-----------------+
///   pose [7]          p_WB (m, W), q_WB  ---->|                 |---> pose [7]          p_WP, q_WP
///   velocity [6]      w_WB_W, v_WB_W     ---->| DespunPlatform  |---> velocity [6]      w_WP_W, v_WP_W
///   acceleration [6]  alpha_WB_W, a_WB_W ---->|  (psi)          |---> acceleration [6]  alpha_WP_W, a_WP_W
///                                             +-----------------+---> encoder [2]       psi (rad), psi_dot (rad/s)
/// @endcode
/// The inputs have SimbodyPlant's layout (SpinnerPlant's pose, velocity and acceleration, or
/// PrescribedSpin's), and so do the outputs, for P: a Lidar and an Imu wired to the outputs
/// take them unchanged, and their mounts X_BS, X_BI become X_PS, X_PI (P's origin is B's, so a
/// sensor on P sits where it sits on B).
///
/// The platform turns about z_B by -psi, driven at exactly the body's yaw rate about its own
/// axis (an ideal motor and speed loop): with e_z = z_B, z = R_WB e_z (in W), w = w_WB_W,
/// w_z = z . w (= w_B,z, the body's rate about z_B), alpha = alpha_WB_W,
/// @code
///   psi' = w_z,  psi(0) = 0                                  (the one continuous state)
///   R_BP = R_z(-psi),  R_WP = R_WB R_z(-psi),  p_WP = p_WB   (P's origin is B's)
///   w_WP = w - w_z z                                          (w_PB = psi' e_z, so w_WP_B = (w_x, w_y, 0))
///   alpha_WP = alpha - (z . alpha) z - w_z (w x z)            (d/dt of the line above: z' = w x z,
///                                                              w_z' = (w x z) . w + z . alpha = z . alpha)
///   v_WP = v_WB,  a_WP = a_WB
///   encoder = (psi, w_z)                                      (what the gimbal's encoder reports)
/// @endcode
/// In P the same reads w_WP_P = R_z(psi) (w_x, w_y, 0) and alpha_WP_P = R_z(psi) ((alpha_x,
/// alpha_y, 0) + w_z e_z x (w_x, w_y, 0)), with w_B = (w_x, w_y, w_z) and alpha_B in B
/// (tests/systems/sensors/despun_platform_test.cc checks both against finite differences of
/// the pose output). P's world yaw is then constant but for what P's own rate (w_x, w_y, 0)
/// turns about the vertical when the body is tilted: for a small tilt, a slow drift (a z_B
/// coning at half-angle theta turns P by the cone's solid angle, 2 pi (1 - cos theta), per turn).
///
/// psi is not wrapped: the encoder reports the multi-turn angle (its cosine and sine are what a
/// consumer needs). The outputs read: pose, the pose input and psi; velocity, pose and
/// velocity; acceleration, all three; encoder, psi, pose and velocity. Each is declared (the
/// framework's grain) as reading every input and the state, so wired to SpinnerPlant each
/// depends, through the plant's acceleration, on rpm_cmd; what reads them (the Lidar and the
/// Imu, which sample; the flight stack, whose outputs depend on discrete state only) breaks
/// that dependence, so the loop has no algebraic loop.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class DespunPlatform final : public LeafSystem {
 public:
  DespunPlatform();

  const InputPort& get_pose_input_port() const { return get_input_port(0); }
  const InputPort& get_velocity_input_port() const { return get_input_port(1); }
  const InputPort& get_acceleration_input_port() const { return get_input_port(2); }
  const OutputPort& get_pose_output_port() const { return get_output_port(0); }
  const OutputPort& get_velocity_output_port() const { return get_output_port(1); }
  const OutputPort& get_acceleration_output_port() const { return get_output_port(2); }
  const OutputPort& get_encoder_output_port() const { return get_output_port(3); }

  /// psi in `context` (this system's context), rad.
  double angle(const Context& context) const;
  /// Sets psi in `context` (this system's context); throws std::invalid_argument unless finite.
  void set_angle(Context* context, double psi_rad) const;

 private:
  void CalcPose(const Context& context, Eigen::VectorXd* y) const;
  void CalcVelocity(const Context& context, Eigen::VectorXd* y) const;
  void CalcAcceleration(const Context& context, Eigen::VectorXd* y) const;
  void CalcEncoder(const Context& context, Eigen::VectorXd* y) const;
  void DoCalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const override;
};

}  // namespace spinner::systems
