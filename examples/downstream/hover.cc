// The SPINNER plant (Simbody, rotor aerodynamics, 30 mm anti-torque plates) takes off from the
// ground under the hover controller, climbs to 1 m and spins up; prints where it is after 10 s
// and the spin rate the plates hold it at (the paper measures 9.3 rad/s for 30 mm plates).
// Built against an installed Spinner (see CMakeLists.txt) and, in Spinner's own tree, as
// spinner-hover-downstream, so that a test can compare the two.
#include <cstdio>

#include <Eigen/Core>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/controllers/hover_controller.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/vehicle/vehicle_model.h"

int main() {
  using namespace spinner;
  const physics::SpinnerParams params = physics::DefaultSpinnerParams();  // configs/spinner.yaml
  // The controller's model of the vehicle (Eqs. 1-5): the plant's nominal values.
  const vehicle::VehicleModel model = physics::MakeVehicleModel(params);

  systems::DiagramBuilder builder;
  auto* plant = builder.AddNamedSystem<physics::SpinnerPlant>("plant", params);
  auto* controller = builder.AddNamedSystem<systems::HoverController>("controller", model);
  auto* target = builder.AddNamedSystem<systems::Constant>("target", Eigen::Vector3d(0, 0, 1));
  auto* air = builder.AddNamedSystem<systems::Constant>("still_air", Eigen::Vector3d::Zero());
  builder.Connect(plant->get_state_output_port(), controller->get_state_input_port());
  builder.Connect(target->get_output_port(0), controller->get_position_ref_input_port());
  builder.Connect(controller->get_rpm_cmd_output_port(), plant->get_rpm_cmd_input_port());
  builder.Connect(air->get_output_port(0), plant->get_wind_input_port());
  auto diagram = builder.Build();

  systems::Simulator simulator(*diagram);
  systems::Context& plant_context =
      diagram->GetMutableSubsystemContext(*plant, &simulator.get_mutable_context());
  plant->SetRestingOnGround(&plant_context, 0.0, 0.0, 0.0);
  systems::IntegratorConfig integrator;
  integrator.variable.rtol = integrator.variable.atol = 1e-6;
  simulator.set_integrator(systems::MakeIntegrator("cvode-bdf", integrator));
  simulator.AdvanceTo(10.0);

  const physics::SpinnerState s = plant->GetSpinnerState(plant_context);
  std::printf("t = %.1f s: position (%.4f, %.4f, %.4f) m, spin rate %.4f rad/s\n",
              simulator.get_context().get_time(), s.p_W.x(), s.p_W.y(), s.p_W.z(), s.w_B.z());
  return 0;
}
