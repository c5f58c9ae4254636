#pragma once
/// @file
/// SimbodyPlant: rigid bodies on joints, simulated by Simbody, as one block.
///
/// @code
///                                +--------------+
///   body_force  [3] N,   B   --->|              |---> pose [7]      p_WBo (m, W), q_WB (w,x,y,z)
///   body_torque [3] N m, B   --->| SimbodyPlant |---> velocity [6]  w_WB_W (rad/s), v_WBo_W (m/s)
///   (<name>_force, ... for       |              |---> angular_velocity_body [3]  w_WB_B (rad/s)
///    more bodies with ports)     |              |---> acceleration [6]  alpha_WB_W (rad/s^2),
///                                +--------------+                       a_WBo_W (m/s^2)
/// @endcode
///
/// Frames. W is the world (Simbody's Ground), z up; gravity defaults to
/// (0, 0, -9.81) m/s^2 in W. B is a body's frame, Bo its origin, Bcm its centre
/// of mass at `com_m` (in B). "x_W" is a vector expressed in W, "x_B" in B.
/// q_WB rotates B-components into W-components (v_W = q_WB v_B).
///
/// Ports. The force and torque inputs act on the body's centre of mass and are
/// expressed in B (a force alone exerts no torque about Bcm). Pose, velocity
/// and acceleration are those of the body frame: its origin Bo (which is the
/// centre of mass when com_m = 0, the usual choice) and its rotation. Body 0's
/// ports are named as drawn; another body added with ports = true gets
/// `<name>_force`, `<name>_torque`, `<name>_pose`, `<name>_velocity`,
/// `<name>_angular_velocity_body` and `<name>_acceleration`. The pose and
/// velocity outputs depend on the state only; acceleration also on the inputs.
/// Unused force inputs must still be given a value (e.g. FixValue zero).
///
/// State. x = [q; v] is exactly Simbody's [q; u] (num_z = 0), bodies in the
/// order they were added. A Free body has q = (q_WB w,x,y,z; p_WBo_W), 7, and
/// u = (w_WB_W; v_WBo_W), 6 — Simbody's Free mobilizer with coincident frames.
/// A Pin body has q = angle (rad) and u = rate (rad/s) about the common z axis
/// of its joint frames F (on the parent) and M (on the child).
///
/// Derivatives, per evaluation:
/// @code
///   ws = this context's Simbody State (per-context scratch; never shared)
///   ws.q, ws.u, ws.t <- context;  realize(Velocity)      // kinematics of every body
///   loads <- DoCalcAppliedLoads(context, kinematics)     // default: the force/torque ports
///   Force::DiscreteForces in ws <- loads shifted to Bo and rotated to W
///   realize(Acceleration);  xdot <- (ws.qdot, ws.udot)
/// @endcode
/// The realization is stamped with the context's cache epoch, so outputs
/// evaluated at the same state and inputs (e.g. `acceleration` right after a
/// derivative evaluation) reuse it. Pose, velocity and angular_velocity_body
/// of a Free body are read from q and u directly (no realization; equal to
/// Simbody's to round-off). Spinner's side allocates nothing after the first
/// evaluation in a context; Simbody 3.7's realize(Acceleration) itself
/// allocates one temporary Vector (two heap blocks) per call.
///
/// Projection: ProjectState renormalizes every quaternion exactly (a few
/// flops). Simbody's System::project is not used for that: it renormalizes
/// only when |1 - |q|| exceeds its accuracy, and costs a realization. If a hook added
/// constraints, System::project (accuracy 1e-10) runs after the
/// renormalization. CalcConstraintError is max |1 - |q|| over the quaternions
/// and, with constraints, Simbody's largest position or velocity error.
///
/// Extending (the vehicle): add bodies and Pin joints to the MultibodySpec;
/// add Simbody force elements or constraints with MultibodySpec::AddSimbodyHook
/// from a physics/*.cc that includes simbody_plant_internal.h; and derive from
/// SimbodyPlant, declaring more ports in the derived constructor and
/// overriding DoCalcAppliedLoads to apply body loads and joint (mobility)
/// forces computed from the kinematics and the derived ports.

#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/physics/multibody_spec.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::physics {

namespace internal {
struct SimbodyWorkspace;  // simbody_plant_internal.h (Simbody types; physics/*.cc only)
}  // namespace internal

/// One body's pose and velocity (frames as in the file comment).
struct BodyKinematics {
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Matrix3d R_WB = Eigen::Matrix3d::Identity();
  Eigen::Vector3d p_WBo_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_WB_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_WBo_W = Eigen::Vector3d::Zero();
};
using MultibodyKinematics = std::vector<BodyKinematics>;

/// What DoCalcAppliedLoads fills (all zero on entry).
struct AppliedLoads {
  std::vector<Eigen::Vector3d> force_B;   ///< per body: N, in B, acting at Bcm
  std::vector<Eigen::Vector3d> torque_B;  ///< per body: N m, in B
  Eigen::VectorXd mobility;               ///< per u: generalized force (a Pin's: N m about z)
  std::vector<Eigen::Vector3d> com_B;     ///< per body: Bcm in B (set by the plant)
  /// Adds force_B acting at point_B (both in B) of `body`: a force at Bcm plus
  /// the torque (point_B - com_B) x force_B.
  void AddForceAtPoint(int body, const Eigen::Vector3d& point_B, const Eigen::Vector3d& force_B);
};

class SimbodyPlant : public systems::LeafSystem {
 public:
  /// Builds the Simbody model from `spec` (which needs at least one body).
  explicit SimbodyPlant(MultibodySpec spec);
  ~SimbodyPlant() override;

  const MultibodySpec& spec() const { return spec_; }
  int num_bodies() const { return spec_.num_bodies(); }
  int num_q() const { return nq_; }
  int num_v() const { return nv_; }
  /// Where body `body`'s q (u) start in the q (v) part of the state.
  int body_q_start(int body) const;
  int body_v_start(int body) const;
  int num_quaternions() const { return static_cast<int>(quaternion_q_.size()); }

  /// Ports of a body declared with ports = true (throws otherwise).
  const systems::InputPort& get_force_input_port(int body = 0) const;
  const systems::InputPort& get_torque_input_port(int body = 0) const;
  const systems::OutputPort& get_pose_output_port(int body = 0) const;
  const systems::OutputPort& get_velocity_output_port(int body = 0) const;
  const systems::OutputPort& get_angular_velocity_body_output_port(int body = 0) const;
  const systems::OutputPort& get_acceleration_output_port(int body = 0) const;

  // --- Setting state (Free bodies; the quaternion is normalized) -------------
  void SetPose(systems::Context* context, const Eigen::Vector3d& p_WBo_W,
               const Eigen::Quaterniond& q_WB, int body = 0) const;
  void SetVelocity(systems::Context* context, const Eigen::Vector3d& w_WB_W,
                   const Eigen::Vector3d& v_WBo_W, int body = 0) const;
  /// Sets w_WB_W = R_WB w_WB_B from the body-frame rate (call after SetPose).
  void SetAngularVelocityBody(systems::Context* context, const Eigen::Vector3d& w_WB_B,
                              int body = 0) const;
  /// Pin bodies: the joint angle (rad) and rate (rad/s).
  void SetPinAngle(systems::Context* context, int body, double angle_rad) const;
  void SetPinRate(systems::Context* context, int body, double rate_rad_s) const;

  // --- Queries through Simbody (any body) ------------------------------------
  BodyKinematics CalcBodyKinematics(const systems::Context& context, int body) const;
  /// [alpha_WB_W; a_WBo_W]; evaluates the inputs.
  Eigen::Matrix<double, 6, 1> CalcBodyAcceleration(const systems::Context& context,
                                                   int body) const;
  /// Kinetic energy of all bodies, J.
  double CalcKineticEnergy(const systems::Context& context) const;
  /// [angular momentum about Wo; linear momentum], both in W.
  Eigen::Matrix<double, 6, 1> CalcMomentumWorld(const systems::Context& context) const;

  /// True if there are quaternions (Free bodies) or hook-added constraints.
  bool HasStateProjection() const override { return !quaternion_q_.empty() || has_constraints_; }

 protected:
  /// Loads on the bodies for the current evaluation; `loads` is zeroed and
  /// sized first. The default adds each ported body's force and torque
  /// inputs; a derived plant calls it and adds its own (e.g. rotor thrust at
  /// the hubs with AddForceAtPoint, motor torque in `mobility`).
  virtual void DoCalcAppliedLoads(const systems::Context& context,
                                  const MultibodyKinematics& kinematics,
                                  AppliedLoads* loads) const;

  /// For derived plants in physics/*.cc (see simbody_plant_internal.h).
  const internal::SimbodyModel& simbody_model() const { return *model_; }
  /// The context's Simbody State realized through Velocity, or through
  /// Acceleration with the applied loads if `with_loads`.
  const internal::SimbodyWorkspace& EvalSimbody(const systems::Context& context,
                                                bool with_loads) const;

 private:
  struct BodyPorts {
    int force = -1, torque = -1;
    int pose = -1, velocity = -1, angular_velocity_body = -1, acceleration = -1;
  };
  void DoCalcTimeDerivatives(const systems::Context& context,
                             systems::ContinuousState* derivatives) const final;
  void DoProjectState(systems::Context* context) const final;
  double DoCalcConstraintError(const systems::Context& context) const final;
  void DeclareBodyPorts(int body);
  const BodyPorts& CheckPorts(int body) const;
  const BodyPorts& CheckLoadPorts(int body) const;
  void CheckBody(int body, const char* what) const;
  void CheckFree(int body, const char* what) const;
  void CalcPose(int body, const systems::Context& context, Eigen::VectorXd* y) const;
  void CalcVelocity(int body, const systems::Context& context, Eigen::VectorXd* y) const;
  void CalcAngularVelocityBody(int body, const systems::Context& context,
                               Eigen::VectorXd* y) const;
  void CalcAcceleration(int body, const systems::Context& context, Eigen::VectorXd* y) const;

  MultibodySpec spec_;
  std::unique_ptr<internal::SimbodyModel> model_;
  int nq_ = 0, nv_ = 0;
  std::vector<int> q_start_, v_start_;
  std::vector<int> quaternion_q_;  // q index of each quaternion's w
  bool has_constraints_ = false;    // added by a Simbody hook
  std::vector<BodyPorts> ports_;
  int workspace_index_ = -1;
};

}  // namespace spinner::physics
