#pragma once
/// @file
/// SPINNER's configuration as the studies read it (study/archive.h): the physical range of
/// every key of the vehicle (the `spinner:` subtree, configs/spinner.yaml) and of the flight
/// configuration (FlightConfigYaml(), flight_config.h), then the structs their loaders build
/// (physics::LoadSpinnerParams, LoadFlightStackParams, LoadStateSensorParams). A study's
/// Serialize calls these beside its own fields:
///
/// @code
///   void Serialize(study::Archive* a) {
///     examples::VisitSpinner(a, &vehicle);
///     examples::VisitFlight(a, vehicle, &stack, &state_sensor);
///     a->Visit("study.trials", &trials, study::Between(1, 100));
///   }
/// @endcode
///
/// Every key is range-checked, whether the study's options use it or not (`lio_scene.*` with
/// estimator = state_sensor, say), so that the error names the key the user wrote rather than
/// the one a later consistency check trips over. Relations the blocks check with messages that
/// name no key (the LIO map's voxel, a whole multiple of its leaf) are rules here.

#include <string>

#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/physics/wind_field.h"
#include "spinner/study/archive.h"
#include "spinner/systems/controllers/hover_controller.h"
#include "spinner/systems/sensors/state_sensor.h"
#include "spinner/viewer/replay_recorder.h"

namespace spinner::examples {

/// The `spinner.*` keys' ranges, then `*vehicle` = LoadSpinnerParams of them. `archive` reads a
/// study's whole configuration.
void VisitSpinner(study::Archive* archive, physics::SpinnerParams* vehicle);

/// The keys of FlightConfigYaml(): controller.*, estimator, lio.*, lio_scene.*, sensors.*;
/// then `*stack` (for `vehicle`) and `*state` (FlightParams::Serialize reads the rest of sensors.*).
void VisitFlight(study::Archive* archive, const physics::SpinnerParams& vehicle,
                 diagrams::FlightStackParams* stack, systems::StateSensorParams* state);

/// The hover controller's gains (systems/controllers/hover_controller.h) under `prefix`
/// (position_gain_1_s, ..., attitude_damping: the field names); the vehicle's values come from
/// the model the controller is built with (spinner_hover.h).
void VisitHoverController(study::Archive* archive, const std::string& prefix,
                          systems::HoverControllerParams* controller);

/// What every flying study reads: the vehicle, its flight stack, the state feed and the
/// simulated sensors' errors (sensors.imu, sensors.lidar_imu, sensors.lidar).
struct FlightParams {
  physics::SpinnerParams vehicle;
  diagrams::FlightStackParams stack;
  systems::StateSensorParams state;
  systems::ImuParams imu = diagrams::SimulatedVehicleParams::BodyImuParams();  ///< the FCU's
  systems::ImuParams lidar_imu;  ///< the Mid-360's (its mount follows the LiDAR's)
  systems::LidarParams lidar;
  /// sensors.lidar.despun: the vehicle's (SimulatedVehicleParams::lidar_despun); the stack's
  /// own flag (stack.lidar_despun) is loaded from the same key.
  bool lidar_despun = false;
  /// replay.*: what the flight's replay/ records (docs/replay.md).
  viewer::ReplayParams replay;
  // Out of line: the struct is large, and inlining its members' construction into every study
  // only costs compile time (and trips GCC's -Wmaybe-uninitialized on the Eigen members).
  FlightParams();
  ~FlightParams();
  FlightParams(const FlightParams&);
  FlightParams& operator=(const FlightParams&);
  /// VisitSpinner and VisitFlight, then LoadSimulatedSensors (flight_config.h) and VisitReplay.
  void Serialize(study::Archive* archive);
  /// The stack flies on its own LIO (estimator: lio).
  bool lio() const { return stack.estimator == diagrams::FlightStackParams::Estimator::kLio; }
  /// "lio" or "state_sensor", as results.json says.
  const char* estimator_name() const { return lio() ? "lio" : "state_sensor"; }
  /// These, flying `vehicle` instead: the stack loaded from `config` for it, its NMPC model's yaw
  /// damping from the vehicle's steady spin rate (SpinnerPlant::CalcSteadyYawRate).
  FlightParams ForVehicle(const physics::SpinnerParams& vehicle, const study::Config& config) const;
};

/// replay.* (flight_config.h's keys) into `*replay`, each range-checked.
void VisitReplay(study::Archive* archive, viewer::ReplayParams* replay);

/// Dryden turbulence (physics/wind_field.h) under `prefix`: `<prefix>.enabled` (if
/// `has_enabled`; otherwise it is on), sigma_m_s [3], length_scale_m [3], convection_speed_m_s.
void VisitTurbulence(study::Archive* archive, const std::string& prefix, bool has_enabled,
                     physics::DrydenParams* dryden);

/// The integrators a study may name (diagrams/simulator/integrator_factory.h).
study::OneOf Integrators();

/// A study's integrator: its name at `integrator`, and whichever of `step_s` (the fixed step)
/// and `rtol` (the tolerance of the variable-step methods, also their atol) its defaults have.
struct IntegratorChoice {
  std::string name;
  systems::IntegratorConfig config;
  /// `archive` is the map that holds the keys (a study's `study` archive, say).
  void Serialize(study::Archive* archive);
};

}  // namespace spinner::examples
