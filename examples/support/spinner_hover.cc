#include "examples/support/spinner_hover.h"

#include <algorithm>

#include "spinner/systems/primitives/constant.h"

namespace spinner::examples {

SpinnerHoverSystems AddSpinnerHover(systems::DiagramBuilder* builder,
                                    const physics::SpinnerParams& vehicle,
                                    const systems::HoverControllerParams& gains,
                                    const Eigen::Vector3d& position_ref_m) {
  SpinnerHoverSystems s;
  s.plant = builder->AddNamedSystem<physics::SpinnerPlant>("plant", vehicle);
  s.controller = builder->AddNamedSystem<systems::HoverController>(
      "controller", physics::MakeVehicleModel(vehicle), gains);
  auto* ref = builder->AddNamedSystem<systems::Constant>("position_ref", position_ref_m);
  auto* still = builder->AddNamedSystem<systems::Constant>("still_air", Eigen::Vector3d::Zero());
  builder->Connect(s.plant->get_state_output_port(), s.controller->get_state_input_port());
  builder->Connect(ref->get_output_port(0), s.controller->get_position_ref_input_port());
  builder->Connect(s.controller->get_rpm_cmd_output_port(), s.plant->get_rpm_cmd_input_port());
  builder->Connect(still->get_output_port(0), s.plant->get_wind_input_port());
  return s;
}

void SetSpinningHover(const systems::Diagram& diagram, const SpinnerHoverSystems& systems,
                      systems::Context* context, const Eigen::Vector3d& position_m,
                      double yaw_rate_rad_s) {
  physics::SpinnerState state;
  state.p_W = position_m;
  state.w_B = Eigen::Vector3d(0.0, 0.0, yaw_rate_rad_s);
  state.rotor_rpm = systems.plant->CalcHoverTrimRpm(yaw_rate_rad_s);
  systems.plant->SetSpinnerState(&diagram.GetMutableSubsystemContext(*systems.plant, context),
                                 state);

  const systems::HoverControllerParams& c = systems.controller->params();
  const vehicle::VehicleModel& m = systems.controller->model();
  double integral = 0.0;
  if (c.altitude_integral_gain > 0.0) {
    const double thrust = m.thrust_coeff_n_per_rpm2 * state.rotor_rpm.squaredNorm();
    const double limit = c.max_integral_accel_m_s2 / c.altitude_integral_gain;
    integral = std::clamp((thrust / m.mass_kg - m.gravity_m_s2) / c.altitude_integral_gain, -limit,
                          limit);
  }
  systems::Context& controller = diagram.GetMutableSubsystemContext(*systems.controller, context);
  controller.get_mutable_continuous_state_vector()[0] = integral;
}

}  // namespace spinner::examples
