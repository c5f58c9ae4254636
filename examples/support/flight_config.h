#pragma once
/// @file
/// The flight stack's and the state feed's configuration, shared by every study that flies
/// SPINNER (spinner-track, spinner-gust): one YAML layout, one loader, the same defaults.
///
/// @code
///   controller:
///     model: mass_kg (0: the plant's)
///     model_error: mass, inertia, drag, thrust_coeff, torque_coeff, motor_time_constant,
///            com_offset_m [3]
///     nmpc:  rate_hz, horizon_stages, stage_dt_s, exact_hessian, max_solve_time_s,
///            max_iterations, accept_iteration_limit, tolerance, latency_compensation_s,
///            model_spin_rate_rad_s,
///            q_position [3], q_tilt [2], q_velocity [3], q_tilt_rate [3], q_thrust [3]
///     indi:  enabled, update_rate_hz, filter_cutoff_hz, filter_damping
///     disturbance_observer: enabled, cutoff_hz, max_accel_m_s2
///     fallback: enabled, stale_after_s, hover_after_s, lio_timeout_s, descend_speed_m_s
///   estimator: state_sensor | lio
///   lio:   scan_leaf_m, map_leaf_m, map_voxel_m, map_radius_m, max_iterations, num_neighbors,
///          max_neighbor_distance_m, plane_threshold_m, point_sigma_m, min_range_m, max_range_m
///   lio_scene: name (garage | forest), origin_m [3]
///   sensors:
///     state: rate_hz, sigma_position_m, sigma_position_drift_m, position_drift_time_s,
///            sigma_velocity_m_s, sigma_attitude_rad, sigma_rate_rad_s, sigma_rate_bias_rad_s
///     imu, lidar_imu: gyro_bias_rad_s [3], accel_bias_m_s2 [3], gyro_scale_error [3],
///            gyro_g_sensitivity_rad_s_per_m_s2 [3], vibration: accel_m_s2, gyro_rad_s,
///            harmonics [n]; lidar_imu also time_offset_s
///     lidar: extrinsic_error_rad [3], extrinsic_error_m [3], self_returns,
///            self_return_arm_radius_m, self_return_blade_fraction, despun
///   replay: enabled, pose_rate_hz, horizon_rate_hz, frame_points, map_period_s, plan_samples
///          (viewer::ReplayParams; docs/replay.md)
///   execution:
///     nmpc, lio: latency (none | constant | measured | samples), latency_s, latency_scale,
///            latency_samples_ms [n], priority
/// @endcode
/// execution.* puts the NMPC and the LIO into execution groups of their own
/// (FlightStackParams::nmpc_group, lio_group): off the fast chain, with their latency modelled in
/// simulation (latency: none keeps them synchronous, the default).
/// sensors.lidar.despun (false by default) flies the same Mid-360 de-spun: the vehicle's
/// SimulatedVehicleParams::lidar_despun and the stack's FlightStackParams::lidar_despun both
/// (LoadSimulatedSensors sets the one, LoadFlightStackParams the other). It needs estimator: lio
/// (ConfigError naming the key otherwise: with state_sensor the studies fly no LiDAR at all, so
/// the key would do nothing) and excludes sensors.lidar.self_returns.
/// sensors.imu, sensors.lidar_imu and sensors.lidar are the simulated hardware's errors
/// (all 0 / off by default): nothing in the flight stack is told them.
/// controller.model and controller.model_error set what the flight stack believes about the
/// vehicle (vehicle::VehicleModel): the plant's nominal model (spinner.*, through
/// physics::MakeVehicleModel), its mass replaced by controller.model.mass_kg unless that is 0,
/// then vehicle::ApplyModelError with the scale factors (1 = exact, each in [0.5, 2]) and the
/// believed centre of mass com_offset_m (B, from the true one; 0 = none).
///
/// A study puts FlightConfigYaml() into its defaults. The NMPC's first solve is one state
/// sample after t = 0 (NmpcParams::start_offset_s), so that it never reads the state feed
/// before its first sample. A value that a block rejects is reported as a ConfigError naming
/// the key (exit status 2 in a study).

#include <string_view>

#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/study/config.h"
#include "spinner/physics/scene.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/sensors/state_sensor.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::examples {

/// The defaults of the file comment's keys (Table III weights, the paper's N and dt).
std::string_view FlightConfigYaml();
/// The replay.* keys' defaults alone (part of FlightConfigYaml()), for a study without a flight
/// stack (spinner-fcu-emulator).
std::string_view ReplayConfigYaml();
/// The same defaults with `estimator` as the default estimator ("state_sensor" or "lio"), and
/// with real_time the NMPC's time limit at one period (max_solve_time_s 0: spinner-fly's) and the NMPC
/// and the LIO in execution groups of their own (execution.*.latency: measured: worker threads).
std::string FlightConfigYaml(std::string_view estimator, bool real_time);

/// The flight stack's model of `plant` (controller.model, controller.model_error: the file
/// comment). @throws ConfigError naming the key (a value out of range, or a model that cannot
/// hover within the plant's motor limits or whose centre of mass leaves the rotor triangle).
vehicle::VehicleModel LoadControllerModel(const study::Config& config,
                                          const physics::SpinnerParams& plant);

/// controller.* for a flight of `plant`: the gains on LoadControllerModel's model
/// (diagrams::FlightStackParamsFor). @throws ConfigError naming the key.
diagrams::FlightStackParams LoadFlightStackParams(const study::Config& config,
                                                  const physics::SpinnerParams& plant);

/// The world a study without its own scene flies in with estimator = lio: lio_scene.name's
/// default scene, moved so that lio_scene.origin_m is the study's origin.
physics::Scene LoadLioScene(const study::Config& config);

/// For a flight with the stack's own LIO (stack->estimator == kLio; otherwise nothing changes):
/// the vehicle gets `scene` (its LiDAR and the LiDAR's IMU), the LIO its mounts
/// (diagrams::SetLioMounts) and its start: level at p0_m, at rest but for the spin w_z --
/// the state SetTrimmedSpinningHover gives the plant (the map's frame is the start's). With
/// stack->lidar_despun the LIO estimates the de-spun platform, whose start is the same but
/// without the spin (psi(0) = 0: P = B, w_P = 0); the vehicle's lidar_despun is the caller's.
void PrepareLioFlight(const physics::Scene& scene, const Eigen::Vector3d& p0_m, double spin_rad_s,
                      diagrams::SimulatedVehicleParams* vehicle, diagrams::FlightStackParams* stack);

/// sensors.imu.*, sensors.lidar_imu.*, sensors.lidar.* into `vehicle`'s imu, lidar_imu and
/// lidar (their other fields kept). @throws ConfigError naming the key.
void LoadSimulatedSensors(const study::Config& config, diagrams::SimulatedVehicleParams* vehicle);

/// sensors.state.*. @throws ConfigError naming the key.
systems::StateSensorParams LoadStateSensorParams(const study::Config& config);

}  // namespace spinner::examples
