#pragma once
/// @file
/// VehicleModel: what the flight software believes about the tri-rotor -- the rigid body and
/// rotor model of the paper's Eqs. 1-5 -- in one type that the hover controller, the NMPC and
/// its prediction model, INDI, the disturbance observer, the flatness map and ThrustToRpm
/// take instead of restating its values. physics::MakeVehicleModel builds it from the
/// plant's SpinnerParams (the plant's nominal values); ApplyModelError makes it wrong by a
/// known amount, so that a study can fly a controller whose model is not the plant.
///
/// Frames and conventions as SpinnerParams: B has its origin at the centre of mass, x_B
/// towards rotor 0, z_B along the thrust; rotor i's thrust u_i = k_t rpm_i^2 acts along z_B
/// at its hub (x_i, y_i), and its drag torque on the airframe is -spin_i k_y u_i about z_B.
///
/// The allocation of Eq. 5, from the rotor thrusts u (N) to the collective thrust and the
/// body torques, is computed here and nowhere else:
/// @code
///   [T; tau_x; tau_y; tau_z] = M_t u,   M_t = [  1            1            1          ]
///                                             [  y_0          y_1          y_2        ]
///                                             [ -x_0         -x_1         -x_2        ]
///                                             [ -k_y spin_0  -k_y spin_1  -k_y spin_2 ]
///   M = rows 1-3 of M_t (invertible for non-collinear hubs): the rows three thrusts can meet
///   c = M^-1 (1, 0, 0)      the thrust split of a collective with zero roll/pitch torque
///   u_hover = M^-1 (m g, 0, 0)
/// @endcode
/// c > 0 (every rotor carries part of a torque-free collective) exactly when the centre of
/// mass lies inside the triangle of the hubs; a model that is to hover must have it.
///
/// There are no defaults: a model comes from MakeVehicleModel (configs/spinner.yaml) or has
/// every field set; ValidateVehicleModel rejects a default-constructed one.

#include <array>

#include <Eigen/Core>

namespace spinner::vehicle {

struct VehicleModel {
  double mass_kg = 0;                                   ///< m, rotors included
  double gravity_m_s2 = 0;                              ///< |g|, along -z_W
  Eigen::Vector3d inertia_kg_m2 = Eigen::Vector3d::Zero();  ///< diag J about the CoM, B
  Eigen::Vector3d drag_kg_s = Eigen::Vector3d::Zero();      ///< diag D of Eq. 2, B
  std::array<Eigen::Vector2d, 3> rotor_xy_m{Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                            Eigen::Vector2d::Zero()};  ///< hubs (x, y) in B
  Eigen::Vector3d spin = Eigen::Vector3d::Zero();  ///< +1: rotor i turns about +z_B
  double thrust_coeff_n_per_rpm2 = 0;              ///< k_t
  double torque_coeff_m = 0;                       ///< k_y
  double min_rpm = 0;
  double max_rpm = 0;
  /// The motors' first-order speed lag. Carried for completeness of the model (and for its
  /// error's key); the controllers treat the rotor thrust as their input and leave the lag
  /// to feedback, so none reads it today.
  double motor_time_constant_s = 0;

  /// M_t of Eq. 5 (file comment).
  Eigen::Matrix<double, 4, 3> CalcFullAllocationMatrix() const;
  /// M: rows T, tau_x, tau_y of M_t.
  Eigen::Matrix3d CalcAllocationMatrix() const;
  /// M^-1: the rotor thrusts of a collective and a roll/pitch torque, u = M^-1 [T; tau_xy].
  Eigen::Matrix3d CalcAllocationInverse() const;
  /// c = M^-1 (1, 0, 0), the first column of M^-1.
  Eigen::Vector3d CalcCollectiveSplit() const;
  /// u_hover = M^-1 (m g, 0, 0), N.
  Eigen::Vector3d CalcHoverThrusts() const;
  /// k_t min_rpm^2 and k_t max_rpm^2, N.
  double min_rotor_thrust_n() const { return thrust_coeff_n_per_rpm2 * min_rpm * min_rpm; }
  double max_rotor_thrust_n() const { return thrust_coeff_n_per_rpm2 * max_rpm * max_rpm; }
  /// The static thrust model inverted: rpm_i = clamp(sqrt(max(u_i, 0) / k_t), min_rpm,
  /// max_rpm), and min_rpm for a non-finite u_i (never NaN).
  Eigen::Vector3d CalcRpmForThrusts(const Eigen::Vector3d& thrust_n) const;
};

/// Throws std::invalid_argument "VehicleModel: <field> must be ..., got <value>" unless every
/// value is finite; m, J, k_t, k_y, max_rpm and the motor time constant positive; g, D and
/// min_rpm >= 0 and min_rpm < max_rpm; spins +/-1; the hubs not collinear (M invertible) and
/// around the centre of mass (c > 0); and max_rpm enough to hover (max u_hover < k_t max_rpm^2).
void ValidateVehicleModel(const VehicleModel& model);

/// How the controllers' model differs from the plant's nominal one: scale factors (1 = exact)
/// and where the model believes the centre of mass is.
struct VehicleModelError {
  double mass = 1.0;                 ///< m
  double inertia = 1.0;              ///< every entry of J
  double drag = 1.0;                 ///< every entry of D
  double thrust_coeff = 1.0;         ///< k_t
  double torque_coeff = 1.0;         ///< k_y
  double motor_time_constant = 1.0;  ///< the motors' lag
  /// The model's centre of mass in the true body frame (from the true CoM), m. The model's
  /// hubs are then at (x_i, y_i) - com_offset_m.xy. Its z part moves nothing in Eqs. 1-5 (the
  /// rotor axes are parallel to z_B, so a thrust has no moment arm about a point on z_B), but
  /// it is checked like the rest.
  Eigen::Vector3d com_offset_m = Eigen::Vector3d::Zero();
};

/// The physical range of every scale factor of VehicleModelError: a model identified from
/// measurements is not off by more than a factor of two.
inline constexpr double kMinModelScale = 0.5;
inline constexpr double kMaxModelScale = 2.0;

/// Throws std::invalid_argument "VehicleModelError: <field> must be ..., got <value>" unless
/// every scale factor is finite and within [kMinModelScale, kMaxModelScale] and com_offset_m
/// is finite.
void ValidateVehicleModelError(const VehicleModelError& error);

/// `nominal` with `error` applied (the struct comments). Validates `error`
/// (ValidateVehicleModelError) and throws std::invalid_argument "VehicleModelError:
/// com_offset_m ..." unless |com_offset_m| is below the nearest hub's distance from the
/// nominal centre of mass; does not validate the result (ValidateVehicleModel).
VehicleModel ApplyModelError(const VehicleModel& nominal, const VehicleModelError& error);

}  // namespace spinner::vehicle
