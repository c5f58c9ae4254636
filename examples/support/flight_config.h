#pragma once
/// @file
/// The flight stack's and the state feed's configuration, shared by every study that flies
/// SPINNER (spinner-track, spinner-gust): one YAML layout, one loader, the same defaults.
///
/// @code
///   controller:
///     nmpc:  rate_hz, horizon_stages, stage_dt_s, exact_hessian, max_solve_time_s,
///            max_iterations, tolerance, model_spin_rate_rad_s,
///            q_position [3], q_tilt [2], q_velocity [3], q_tilt_rate [3], q_thrust [3]
///     indi:  enabled, update_rate_hz, filter_cutoff_hz, filter_damping
///     disturbance_observer: enabled, cutoff_hz, max_accel_m_s2
///   sensors:
///     state: rate_hz, sigma_position_m, sigma_position_drift_m, position_drift_time_s,
///            sigma_velocity_m_s, sigma_attitude_rad, sigma_rate_rad_s, sigma_rate_bias_rad_s
/// @endcode
/// A study puts FlightConfigYaml() into its defaults. The NMPC's first solve is one state
/// sample after t = 0 (NmpcParams::start_offset_s), so that it never reads the state feed
/// before its first sample. A value that a block rejects is reported as a ConfigError naming
/// the key (exit status 2 in a study).

#include <string_view>

#include "diagrams/spinner/flight_stack.h"
#include "examples/support/config.h"
#include "physics/spinner_params.h"
#include "systems/sensors/state_sensor.h"

namespace spinner::examples {

/// The defaults of the file comment's keys (Table III weights, the paper's N and dt).
std::string_view FlightConfigYaml();

/// controller.* over the vehicle's fields (diagrams::FlightStackParamsFor).
/// @throws ConfigError naming the key.
diagrams::FlightStackParams LoadFlightStackParams(const Config& config,
                                                  const physics::SpinnerParams& vehicle);

/// sensors.state.*. @throws ConfigError naming the key.
systems::StateSensorParams LoadStateSensorParams(const Config& config);

}  // namespace spinner::examples
