#pragma once
/// @file
/// SpinnerParams: everything that defines the simulated SPINNER vehicle, and
/// its loading from the `spinner:` subtree of a study's configuration.
///
/// The defaults are `configs/spinner.yaml` (the paper's values, Tables I-II,
/// plus documented assumptions), compiled into the library: DefaultSpinnerYaml()
/// returns that file's text, which a study puts first in its defaults so that
/// `--set spinner.plates.width_m=0.02` and `--config my_vehicle.yaml` work.
///
/// Frames: body frame B with origin at the vehicle's centre of mass (rotors
/// included), x_B towards rotor 0, z_B along the thrust. The mass and inertia
/// are the whole vehicle's (Table II); the plant gives part of them to the
/// three rotor bodies and the rest to the airframe.
///
/// Validation: LoadSpinnerParams rejects, with a one-line ConfigError naming
/// the key and where its value came from, (a) a key that is not in the schema
/// below or a missing one, (b) a value of the wrong type, (c) a value out of
/// range: e.g. a non-positive mass, an inertia that is not positive definite or
/// violates the triangle inequality (also after the rotors' share is taken
/// out), spin directions other than +/-1, rotor positions whose allocation
/// matrix (Eq. 5) is singular, min_rpm >= max_rpm. ValidateSpinnerParams
/// applies the same rules to a struct built in code (std::invalid_argument,
/// naming the key).
///
/// Schema (all keys required; see configs/spinner.yaml for units and sources):
/// @code
///   airframe:    mass_kg, inertia_g_m2 [3], drag_kg_s [3]
///   environment: gravity_m_s2, air_density_kg_m3
///   rotors:      xy_m [6], hub_height_m, spin [3], thrust_coeff_n_per_rpm2,
///                torque_coeff_m, radius_m, mass_kg, axial_inertia_kg_m2, gyroscopics
///   motors:      time_constant_s, min_rpm, max_rpm
///   rotor_aero:  drag, inflow_correction, solidity, lift_slope_per_rad, profile_drag_coeff
///   plates:      enabled, width_m, length_m, depth_m, crossflow_drag_coeff, swirl_ratio
///   ground:      enabled, gear_height_m, stiffness_n_m, dissipation_s_m,
///                friction_coeff, slip_speed_m_s
/// @endcode

#include <array>
#include <filesystem>
#include <string_view>

#include <Eigen/Core>

#include "spinner/physics/anti_torque_plate.h"
#include "spinner/physics/ground_contact.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::study {
class Config;
}  // namespace spinner::study

namespace spinner::physics {

struct SpinnerParams {
  // --- Whole vehicle (Table II) ---------------------------------------------
  double mass_kg = 1.15;
  Eigen::Vector3d inertia_kg_m2{5.59e-3, 5.77e-3, 6.05e-3};  ///< diag J about the CoM
  Eigen::Vector3d drag_kg_s{0.48, 0.50, 0.65};               ///< diag D of Eq. 2
  double gravity_m_s2 = 9.81;
  double air_density_kg_m3 = 1.225;

  // --- Rotors ------------------------------------------------------------------
  /// Hub positions (x, y) in B, m: rotor 0 (0.125, 0), rotors 1, 2 (-0.063, +/-0.108).
  std::array<Eigen::Vector2d, 3> rotor_xy_m{Eigen::Vector2d(0.125, 0.0),
                                            Eigen::Vector2d(-0.063, 0.108),
                                            Eigen::Vector2d(-0.063, -0.108)};
  double hub_height_m = 0.03;                 ///< rotor plane above the CoM
  /// +1: the rotor turns about +z_B (counter-clockwise seen from above). Its
  /// drag torque on the airframe is -spin_i k_y u_i about z_B, so (1, -1, -1)
  /// gives tau_z = k_y(-u0 + u1 + u2) (Eq. 1).
  Eigen::Vector3d spin{1.0, -1.0, -1.0};
  double thrust_coeff_n_per_rpm2 = 1.41e-8;   ///< k_t: u_i = k_t rpm_i^2
  double torque_coeff_m = 0.015;              ///< k_y
  double rotor_radius_m = 0.0648;
  double rotor_mass_kg = 0.015;               ///< propeller + motor bell
  double rotor_axial_inertia_kg_m2 = 7.0e-6;  ///< about the rotor axis
  bool rotor_gyroscopics = true;              ///< false: the rotors' spin inertia -> ~0

  // --- Motors (ESC speed loop) ---------------------------------------------
  double motor_time_constant_s = 0.03;
  double min_rpm = 0.0;
  double max_rpm = 28000.0;

  // --- Rotor aerodynamics beyond k_t w^2 (physics/rotor_aero.h) -------------
  bool rotor_drag = true;          ///< H-force at the hubs
  bool inflow_correction = true;   ///< thrust factor C_T(mu) / C_T(0)
  double solidity = 0.177;
  double lift_slope_per_rad = 5.7;
  double profile_drag_coeff = 0.02;

  // --- Anti-torque plates (physics/anti_torque_plate.h) ---------------------
  bool plates_enabled = true;
  AntiTorquePlateParams plate;

  // --- Ground (physics/ground_contact.h) ------------------------------------
  bool ground_enabled = true;
  double gear_height_m = 0.09;  ///< feet (one under each hub) below the CoM
  GroundContactParams ground;

  // --- Derived ---------------------------------------------------------------
  /// k_t in N/(rad/s)^2.
  double thrust_coeff_n_s2() const;
  /// Thrusts (N) that balance m g with zero roll and pitch moment (Eq. 5 solved:
  /// MakeVehicleModel(*this).CalcHoverThrusts()).
  Eigen::Vector3d CalcHoverThrusts() const;
  /// The same as rotor speeds, rev/min.
  Eigen::Vector3d CalcHoverRpm() const;
};

/// The text of configs/spinner.yaml (one top-level key, `spinner`).
std::string_view DefaultSpinnerYaml();

/// The checks of LoadSpinnerParams on a struct; throws std::invalid_argument
/// "SpinnerParams: <key>: <why>" with the config key (e.g. airframe.mass_kg).
void ValidateSpinnerParams(const SpinnerParams& params);

/// Reads and validates the `spinner` subtree of a study's configuration (pass
/// config.Sub("spinner"); see the file comment). @throws study::ConfigError naming the key.
SpinnerParams LoadSpinnerParams(const study::Config& spinner);

/// The defaults of configs/spinner.yaml.
SpinnerParams DefaultSpinnerParams();

/// The defaults overlaid with the YAML file at `path` (same layout, a top-level
/// `spinner:` key). @throws study::ConfigError naming the file, line and key.
SpinnerParams LoadSpinnerParamsFile(const std::filesystem::path& path);

/// The vehicle as the flight software models it (vehicle/vehicle_model.h): the plant's
/// nominal mass, g, J, D, hubs, spins, k_t, k_y, rpm limits and motor time constant -- the
/// paper's Eqs. 1-5, without the plant's extra effects (rotor aerodynamics, plates,
/// gyroscopics, ground).
vehicle::VehicleModel MakeVehicleModel(const SpinnerParams& params);

}  // namespace spinner::physics
