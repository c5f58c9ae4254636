#pragma once
/// @file
/// PrescribedSpin: a body moving on a prescribed path -- a fixed attitude
/// tilt, spinning about the world vertical at a constant rate, its origin at
/// rest or moving at a constant velocity. The stand-in for the vehicle when a
/// sensor is studied alone (the FoV study, the sensor tests).
///
/// @code
///   +----------------+
///   | PrescribedSpin |---> pose [7]          p_WB (m, W), q_WB (w, x, y, z)
///   |                |---> velocity [6]      w_WB_W (rad/s), v_WB_W (m/s)
///   |                |---> acceleration [6]  alpha_WB_W (rad/s^2), a_WB_W (m/s^2)
///   +----------------+
/// @endcode
/// R_WB(t) = Rz(yaw0 + yaw_rate t) Ry(pitch) Rx(roll), p_WB(t) = p0 + v0 t;
/// so w_WB_W = (0, 0, yaw_rate), alpha = 0, a = 0. The ports have the
/// layout of SimbodyPlant's, so a sensor wired to this block can be wired to
/// the vehicle unchanged. Outputs depend on time only; there is no state.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

struct PrescribedSpinParams {
  Eigen::Vector3d p0_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v0_m_s = Eigen::Vector3d::Zero();
  double yaw0_rad = 0.0;
  double yaw_rate_rad_s = 0.0;
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

class PrescribedSpin final : public LeafSystem {
 public:
  /// Throws std::invalid_argument if a value is not finite.
  explicit PrescribedSpin(const PrescribedSpinParams& params);

  const PrescribedSpinParams& params() const { return params_; }
  /// The analytic pose X_WB(t).
  Eigen::Isometry3d CalcPose(double t) const;

  const OutputPort& get_pose_output_port() const { return get_output_port(0); }
  const OutputPort& get_velocity_output_port() const { return get_output_port(1); }
  const OutputPort& get_acceleration_output_port() const { return get_output_port(2); }

 private:
  void CalcPoseOutput(const Context& context, Eigen::VectorXd* y) const;
  void CalcVelocity(const Context& context, Eigen::VectorXd* y) const;
  void CalcAcceleration(const Context& context, Eigen::VectorXd* y) const;
  PrescribedSpinParams params_;
};

}  // namespace spinner::systems
