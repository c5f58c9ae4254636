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

#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/study/archive.h"
#include "spinner/systems/sensors/state_sensor.h"

namespace spinner::examples {

/// The `spinner.*` keys' ranges, then `*vehicle` = LoadSpinnerParams of them. `archive` reads a
/// study's whole configuration.
void VisitSpinner(study::Archive* archive, physics::SpinnerParams* vehicle);

/// The keys of FlightConfigYaml(): controller.*, estimator, lio.*, lio_scene.*, sensors.state.*;
/// then `*stack` (for `vehicle`) and `*state`.
void VisitFlight(study::Archive* archive, const physics::SpinnerParams& vehicle,
                 diagrams::FlightStackParams* stack, systems::StateSensorParams* state);

/// What every flying study reads: the vehicle, its flight stack and the state feed.
struct FlightParams {
  physics::SpinnerParams vehicle;
  diagrams::FlightStackParams stack;
  systems::StateSensorParams state;
  /// VisitSpinner and VisitFlight.
  void Serialize(study::Archive* archive);
};

/// The integrators a study may name (diagrams/simulator/integrator_factory.h).
study::OneOf Integrators();

}  // namespace spinner::examples
