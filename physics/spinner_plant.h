#pragma once
/// @file
/// SpinnerPlant: the SPINNER tri-rotor in Simbody, with rotors, motors,
/// aerodynamics beyond the controller's model, anti-torque plates, wind and
/// a ground to stand on.
///
/// @code
///                            +--------------+
///   rpm_cmd [3] rev/min ---->|              |---> state [13]  p_W (m), q_WB (w,x,y,z),
///   wind    [3] m/s, W  ---->| SpinnerPlant |                 v_W (m/s), w_B (rad/s)
///                            |              |---> position [3] p_W (m)
///                            |              |---> rotor_rpm [3] rev/min (>= 0, relative to B)
///                            |              |---> specific_force [3] m/s^2, B (an ideal
///                            |              |     accelerometer at the CoM: R^T (a - g))
///                            |              |---> angular_acceleration [3] rad/s^2, B (dw_B/dt)
///                            +--------------+
/// @endcode
/// Frames: W world, z up, ground plane z_W = 0; B body, origin Bo at the
/// vehicle's centre of mass (rotors included), x_B towards rotor 0, z_B along
/// the thrust. p = p_WBo_W, q = q_WB, v = v_WBo_W, w_B = w_WB expressed in B;
/// `state` has the layout of vehicle::BodyState (vehicle/body_state.h).
/// `state`, `position` and `rotor_rpm` depend on the state only; the two
/// accelerations also on the inputs. `wind` is the air's velocity at the
/// vehicle (a WindField, or a Constant zero for still air).
///
/// Bodies (SimbodyPlant, see simbody_plant.h): the airframe on a Free joint,
/// and three rotors on Pin joints about z_B at the hubs (x_i, y_i, h). The
/// vehicle's m and J (Table II) are the totals: each rotor is a point mass at
/// its hub plus a thin disk of axial inertia I_a, and the airframe gets the
/// rest (and a centre of mass offset so that the total one is at Bo). State
/// x = [q_airframe (7); rotor angles (3); w_W (3), v_W (3); rotor rates (3)]
/// (19; rotor rates are relative to the airframe, signed by the spin sense).
///
/// Motors. The ESC's speed loop is modelled as a first-order response of the
/// rotor's speed relative to the airframe, w_i' = (w_cmd,i - w_i) / tau_m with
/// w_cmd,i = clamp(rpm_cmd_i, min_rpm, max_rpm), imposed on each rotor's Pin as
/// a Simbody acceleration-level prescribed Motion. Simbody then computes the
/// motor torque that achieves it -- whatever the rotor's aerodynamic drag
/// torque, the airframe's own angular acceleration and the rotor's inertia
/// demand -- and applies its reaction to the airframe. So the airframe feels
/// the drag torque, the torque to accelerate the rotor (I_a w_i'), and the
/// gyroscopic torque -w_B x h of the rotors' angular momentum
/// h = sum_i I_a spin_i w_i z_B, all from the multibody equations. With
/// rotors.gyroscopics = false, I_a (and the rotors' transverse inertia) are
/// scaled by 1e-9, leaving Eqs. 2-6 exactly.
///
/// Loads (physics/*.h for each model; all in B at the point named):
///  - thrust u_i = k_t rpm_i^2 f_i z_B at hub i, f_i the inflow thrust factor
///    (rotor_aero.h; 1 if rotor_aero.inflow_correction is off);
///  - rotor drag torque -spin_i k_y u_i z_B on rotor i (Eq. 1 for the airframe);
///  - translational drag -D_b (v_B - v_wind,B) at Bo (Eq. 2's -R D R^T (v - v_wind)),
///    where D_b = D - diag(3 c_h, 3 c_h, 0) if rotor_aero.drag is on: the H-forces
///    (c_h = k_h w_hover each) are part of the identified drag D, so the plant's
///    total horizontal drag stays D while its rotor share acts at the hubs;
///  - H-force -k_h w_i v_inplane at hub i (rotor_aero.h);
///  - plate forces on the two halves of plate i (anti_torque_plate.h), with the
///    swirl from rotor i's current thrust;
///  - ground: a compliant contact at a foot under each hub, gear_height below
///    Bo (ground_contact.h);
///  - gravity (Simbody's).
/// The paper's model (Eqs. 2-6) is what remains with rotor_aero.drag,
/// rotor_aero.inflow_correction, plates.enabled, ground.enabled and
/// rotors.gyroscopics off and zero wind.

#include <memory>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/physics/anti_torque_plate.h"
#include "spinner/physics/rotor_aero.h"
#include "spinner/physics/simbody_plant.h"
#include "spinner/physics/spinner_params.h"

namespace spinner::physics {

namespace internal {
struct RotorCommandSlots;  // spinner_plant.cc (Simbody types)
}  // namespace internal

/// A force and a torque about Bo, both in B.
struct Wrench {
  Eigen::Vector3d force = Eigen::Vector3d::Zero();
  Eigen::Vector3d torque = Eigen::Vector3d::Zero();
  Wrench& operator+=(const Wrench& other) {
    force += other.force;
    torque += other.torque;
    return *this;
  }
};

/// The loads on the vehicle by source (everything but gravity), about Bo in B.
struct SpinnerLoads {
  Eigen::Vector3d rotor_rpm = Eigen::Vector3d::Zero();        ///< relative to B, >= 0
  Eigen::Vector3d thrust_n = Eigen::Vector3d::Zero();         ///< u_i
  Eigen::Vector3d thrust_factor = Eigen::Vector3d::Ones();    ///< f_i
  Eigen::Vector3d induced_velocity_m_s = Eigen::Vector3d::Zero();
  Wrench thrust;        ///< the u_i at the hubs
  Wrench rotor_torque;  ///< -spin_i k_y u_i z_B (reaches the airframe through the motors)
  Wrench drag;          ///< -D_b (v - v_wind) at Bo
  Wrench rotor_drag;    ///< H-forces at the hubs
  Wrench plates;        ///< anti-torque plates
  Wrench ground;        ///< contact at the feet
  Wrench Total() const {
    Wrench w = thrust;
    w += rotor_torque;
    w += drag;
    w += rotor_drag;
    w += plates;
    w += ground;
    return w;
  }
};

/// The vehicle's state as the `state` port has it, plus the rotor speeds.
struct SpinnerState {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotor_rpm = Eigen::Vector3d::Zero();  ///< >= 0
};

class SpinnerPlant final : public SimbodyPlant {
 public:
  /// Validates `params` (ValidateSpinnerParams) and builds the model.
  explicit SpinnerPlant(const SpinnerParams& params);
  ~SpinnerPlant() override;

  const SpinnerParams& params() const { return params_; }
  const RotorAero& rotor_aero() const { return *aero_; }
  const AntiTorquePlate& plate() const { return *plate_; }
  /// Body indices: 0 the airframe, 1 + i rotor i.
  static constexpr int airframe_body() { return 0; }
  static constexpr int rotor_body(int i) { return 1 + i; }
  /// The horizontal drag left at Bo (D_b of the file comment), kg/s.
  const Eigen::Vector3d& body_drag_kg_s() const { return body_drag_; }

  const systems::InputPort& get_rpm_cmd_input_port() const { return get_input_port(rpm_cmd_); }
  const systems::InputPort& get_wind_input_port() const { return get_input_port(wind_); }
  const systems::OutputPort& get_state_output_port() const { return get_output_port(state_); }
  const systems::OutputPort& get_position_output_port() const { return get_output_port(position_); }
  const systems::OutputPort& get_rotor_rpm_output_port() const { return get_output_port(rotor_rpm_); }
  const systems::OutputPort& get_specific_force_output_port() const {
    return get_output_port(specific_force_);
  }
  const systems::OutputPort& get_angular_acceleration_output_port() const {
    return get_output_port(angular_acceleration_);
  }

  /// Sets the airframe's pose and velocity and the rotors' speeds (rev/min,
  /// >= 0, each turning in its spin sense); rotor angles are left as they are.
  void SetSpinnerState(systems::Context* context, const SpinnerState& state) const;
  SpinnerState GetSpinnerState(const systems::Context& context) const;
  /// The vehicle resting level on the ground at (x, y), yaw angle `yaw_rad`,
  /// rotors stopped, with its feet at the static deflection.
  void SetRestingOnGround(systems::Context* context, double x_m, double y_m, double yaw_rad) const;

  /// The loads at the context's state and inputs (evaluates both inputs).
  SpinnerLoads CalcLoads(const systems::Context& context) const;

  /// Rotor speeds (rev/min) for a level hover in still air at yaw rate
  /// `yaw_rate_rad_s`, far from the ground, motors steady: Newton on the
  /// plant's own vertical and roll/pitch accelerations (so every effect that
  /// is switched on is included). Starts from params().CalcHoverRpm().
  /// @throws std::runtime_error if it does not converge.
  Eigen::Vector3d CalcHoverTrimRpm(double yaw_rate_rad_s) const;
  /// The yaw rate (rad/s) at which a trimmed level hover in still air has
  /// zero yaw acceleration: the quasi-static steady spin. @throws
  /// std::runtime_error if there is none within +/-300 rad/s.
  double CalcSteadyYawRate() const;

 protected:
  void DoCalcAppliedLoads(const systems::Context& context, const MultibodyKinematics& kinematics,
                          AppliedLoads* loads) const override;

 private:
  SpinnerPlant(const SpinnerParams& params, std::shared_ptr<internal::RotorCommandSlots> slots);
  void ComputeLoads(const systems::Context& context, const BodyKinematics& airframe,
                    SpinnerLoads* breakdown, AppliedLoads* loads) const;
  Eigen::Vector3d RotorRpm(const systems::Context& context) const;
  // Hover evaluation helpers (a private context per call).
  Eigen::Matrix<double, 6, 1> HoverAcceleration(systems::Context* context, double yaw_rate,
                                                const Eigen::Vector3d& rpm) const;
  void CalcState(const systems::Context& context, Eigen::VectorXd* y) const;
  void CalcPosition(const systems::Context& context, Eigen::VectorXd* y) const;
  void CalcRotorRpm(const systems::Context& context, Eigen::VectorXd* y) const;
  void CalcSpecificForce(const systems::Context& context, Eigen::VectorXd* y) const;
  void CalcAngularAcceleration(const systems::Context& context, Eigen::VectorXd* y) const;

  SpinnerParams params_;
  std::shared_ptr<internal::RotorCommandSlots> slots_;
  std::unique_ptr<RotorAero> aero_;
  std::unique_ptr<AntiTorquePlate> plate_;
  Eigen::Vector3d body_drag_ = Eigen::Vector3d::Zero();
  double k_t_rad_ = 0.0;  // N/(rad/s)^2
  int rpm_cmd_ = -1, wind_ = -1;
  int state_ = -1, position_ = -1, rotor_rpm_ = -1, specific_force_ = -1,
      angular_acceleration_ = -1;
};

}  // namespace spinner::physics
