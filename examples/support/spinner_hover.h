#pragma once
/// @file
/// The SPINNER vehicle hovering under the simple hover controller, as a diagram fragment that
/// the studies share (spinner-plates flies it from the ground; spinner-integrators' problem
/// `spinner_hover` integrates it in a steady spinning hover).
///
/// @code
///   [Constant position_ref] --> [HoverController] --rpm_cmd--> [SpinnerPlant] --state--+
///                                      ^                          ^ wind              |
///                                      +------------ state -------|-------------------+
///                                                  [Constant 0] --+ (still air)
/// @endcode
/// Systems are named "plant", "controller", "position_ref" and "still_air". The diagram has no
/// events: the controller is continuous (its only state is the altitude-error integral), so an
/// integrator runs it without restarts.
///
/// The controller flies on the plant's nominal model (physics::MakeVehicleModel).

#include <Eigen/Core>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/diagram_builder.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/controllers/hover_controller.h"

namespace spinner::examples {

struct SpinnerHoverSystems {
  physics::SpinnerPlant* plant = nullptr;
  systems::HoverController* controller = nullptr;
};

/// Adds the plant, the controller (`gains` on MakeVehicleModel(vehicle)), a constant position
/// reference `position_ref_m` (W) and still air to `builder` and connects them as in the file
/// comment. The caller may add more (a log) and then Build().
SpinnerHoverSystems AddSpinnerHover(systems::DiagramBuilder* builder,
                                    const physics::SpinnerParams& vehicle,
                                    const systems::HoverControllerParams& gains,
                                    const Eigen::Vector3d& position_ref_m);

/// Puts `context` (of `diagram`, which holds `systems`) in a trimmed spinning hover: the
/// airframe level at `position_m` with yaw angle 0, at rest but for w_B = (0, 0, yaw_rate),
/// rotor speeds SpinnerPlant::CalcHoverTrimRpm(yaw_rate) (motors steady: commanded = actual
/// is what the trim assumes) and the controller's altitude integral at the value that makes
/// its collective T = m (g + k_iz int e_z) equal the trim rotors' thrust under its own model,
/// sum k_t rpm_i^2 (clamped to its anti-windup limit). What remains is the small mismatch
/// between the controller's balanced allocation and the plant's trim (plates, H-forces,
/// inflow, gyroscopics), which the attitude loop absorbs within ~0.3 s.
/// @throws std::runtime_error if the trim does not converge.
void SetSpinningHover(const systems::Diagram& diagram, const SpinnerHoverSystems& systems,
                      systems::Context* context, const Eigen::Vector3d& position_m,
                      double yaw_rate_rad_s);

}  // namespace spinner::examples
