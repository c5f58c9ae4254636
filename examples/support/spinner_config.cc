#include "examples/support/spinner_config.h"

#include <cmath>

#include "examples/support/flight_config.h"
#include "examples/support/spinner_hover.h"
#include "spinner/physics/spinner_plant.h"

namespace spinner::examples {

using study::Between;
using study::Exactly;
using study::NonNegative;
using study::Positive;

void VisitSpinner(study::Archive* a, physics::SpinnerParams* vehicle) {
  a->Check("spinner.airframe.mass_kg", Positive(100.0));
  a->Check("spinner.airframe.inertia_g_m2", Positive(1e5), Exactly(3));
  a->Check("spinner.airframe.drag_kg_s", NonNegative(100.0), Exactly(3));
  a->Check("spinner.environment.gravity_m_s2", NonNegative(30.0));
  a->Check("spinner.environment.air_density_kg_m3", Positive(10.0));
  a->Check("spinner.rotors.xy_m", Between(-10.0, 10.0), Exactly(6));
  a->Check("spinner.rotors.hub_height_m", Between(-1.0, 1.0));
  a->Check("spinner.rotors.spin", Between(-1.0, 1.0), Exactly(3));
  a->Check("spinner.rotors.thrust_coeff_n_per_rpm2", Positive(1e-3));
  a->Check("spinner.rotors.torque_coeff_m", Positive(1.0));
  a->Check("spinner.rotors.radius_m", Positive(2.0));
  a->Check("spinner.rotors.mass_kg", Positive(10.0));
  a->Check("spinner.rotors.axial_inertia_kg_m2", Positive(1.0));
  a->Check("spinner.rotors.gyroscopics");
  a->Check("spinner.motors.time_constant_s", Positive(10.0));
  a->Check("spinner.motors.min_rpm", NonNegative(1e6));
  a->Check("spinner.motors.max_rpm", Positive(1e6));
  a->Check("spinner.rotor_aero.drag");
  a->Check("spinner.rotor_aero.inflow_correction");
  a->Check("spinner.rotor_aero.solidity", Positive(1.0));
  a->Check("spinner.rotor_aero.lift_slope_per_rad", Positive(20.0));
  a->Check("spinner.rotor_aero.profile_drag_coeff", Positive(1.0));
  a->Check("spinner.plates.enabled");
  a->Check("spinner.plates.width_m", Positive(1.0));
  a->Check("spinner.plates.length_m", Positive(1.0));
  a->Check("spinner.plates.depth_m", NonNegative(1.0));
  a->Check("spinner.plates.crossflow_drag_coeff", Positive(10.0));
  a->Check("spinner.plates.swirl_ratio", NonNegative(100.0));
  a->Check("spinner.ground.enabled");
  a->Check("spinner.ground.gear_height_m", Positive(1.0));
  a->Check("spinner.ground.stiffness_n_m", Positive(1e7));
  a->Check("spinner.ground.dissipation_s_m", NonNegative(1e4));
  a->Check("spinner.ground.friction_coeff", NonNegative(10.0));
  a->Check("spinner.ground.slip_speed_m_s", Positive(10.0));
  a->Load({"spinner"}, [&] { *vehicle = physics::LoadSpinnerParams(a->config().Sub("spinner")); });
}

void VisitFlight(study::Archive* a, const physics::SpinnerParams& vehicle,
                 diagrams::FlightStackParams* stack, systems::StateSensorParams* state) {
  // The controllers' model: 0 (the plant's mass) or a mass; scale factors on the plant's values
  // (flight_config.h checks that the model can still hover).
  a->Check("controller.model.mass_kg", NonNegative(100.0));
  for (const char* k : {"mass", "inertia", "drag", "thrust_coeff", "torque_coeff", "motor_time_constant"}) {
    a->Check(std::string("controller.model_error.") + k, Between(0.5, 2.0));
  }
  a->Check("controller.model_error.com_offset_m", Between(-0.1, 0.1), Exactly(3));
  a->Check("controller.nmpc.rate_hz", Positive(1000.0));
  a->Check("controller.nmpc.horizon_stages", Between(1, 200));
  a->Check("controller.nmpc.stage_dt_s", Positive(1.0));
  a->Check("controller.nmpc.exact_hessian");
  a->Check("controller.nmpc.max_solve_time_s", NonNegative(10.0));
  a->Check("controller.nmpc.max_iterations", Between(1, 1000));
  a->Check("controller.nmpc.accept_iteration_limit");
  a->Check("controller.nmpc.tolerance", Positive(1.0));
  a->Check("controller.nmpc.latency_compensation_s", NonNegative(10.0));
  a->Check("controller.nmpc.model_spin_rate_rad_s", Positive(100.0));
  a->Check("controller.nmpc.q_position", NonNegative(1e6), Exactly(3));
  a->Check("controller.nmpc.q_tilt", NonNegative(1e6), Exactly(2));
  a->Check("controller.nmpc.q_velocity", NonNegative(1e6), Exactly(3));
  a->Check("controller.nmpc.q_tilt_rate", NonNegative(1e6), Exactly(3));
  a->Check("controller.nmpc.q_thrust", NonNegative(1e6), Exactly(3));
  a->Check("controller.indi.enabled");
  a->Check("controller.indi.update_rate_hz", Between(200.0, 1e4));
  a->Check("controller.indi.filter_cutoff_hz", Positive(5e3));
  a->Check("controller.indi.filter_damping", Positive(10.0));
  a->Check("controller.disturbance_observer.enabled");
  a->Check("controller.disturbance_observer.cutoff_hz", Positive(1e3));
  a->Check("controller.disturbance_observer.max_accel_m_s2", Positive(100.0));
  a->Check("controller.fallback.enabled");
  a->Check("controller.fallback.stale_after_s", Positive(10.0));
  a->Check("controller.fallback.hover_after_s", Positive(10.0));
  a->Check("controller.fallback.lio_timeout_s", Positive(100.0));
  a->Check("controller.fallback.descend_speed_m_s", Between(0.05, 2.0));
  for (const std::string group : {"execution.nmpc", "execution.lio"}) {
    a->Check(group + ".latency", study::OneOf({"none", "constant", "measured", "samples"}));
    a->Check(group + ".latency_s", NonNegative(10.0));
    a->Check(group + ".latency_scale", Positive(100.0));
    a->Check(group + ".latency_samples_ms", NonNegative(1e4), study::Lengths(0, 1000000));
    a->Check(group + ".priority", Between(0, 99));
  }
  a->Check("estimator", study::OneOf({"state_sensor", "lio"}));
  double leaf = 0, voxel = 0, min_range = 0, max_range = 0;
  a->Check("lio.scan_leaf_m", Positive(10.0));
  a->Visit("lio.map_leaf_m", &leaf, Positive(10.0));
  a->Visit("lio.map_voxel_m", &voxel, Positive(100.0));
  const double cells = std::round(voxel / leaf);
  a->Require({"lio.map_leaf_m", "lio.map_voxel_m"},
             cells >= 1.0 && cells <= 1000.0 && std::abs(voxel / leaf - cells) <= 1e-6 * cells,
             "lio.map_voxel_m must be a whole multiple (1 to 1000) of lio.map_leaf_m");
  a->Check("lio.map_radius_m", Positive(1e4));
  a->Check("onboard_map.enabled");
  a->Check("onboard_map.resolution_m", Between(0.02, 5.0));
  a->Check("onboard_map.window_size_m", Between(1.0, 500.0), Exactly(3));
  a->Check("onboard_map.inflation_radius_m", NonNegative(3.0));
  a->Check("planner.horizon_m", Positive(100.0));
  a->Check("planner.replan_period_s", Positive(10.0));
  a->Check("planner.latency_s", NonNegative(5.0));
  a->Check("planner.cruise_velocity_m_s", Positive(20.0));
  a->Check("planner.max_velocity_m_s", Positive(30.0));
  a->Check("planner.max_acceleration_m_s2", Positive(30.0));
  a->Check("planner.max_tilt_deg", Between(1.0, 80.0));
  a->Check("planner.vertical_band_m", NonNegative(10.0));
  a->Check("planner.heuristic_weight", Between(1.0, 10.0));
  a->Check("planner.clearance_cost", NonNegative(100.0));
  a->Check("planner.brake_deceleration_m_s2", Positive(30.0));
  a->Check("planner.acceptance_radius_m", Positive(50.0));
  a->Check("lio.max_iterations", Between(1, 100));
  a->Check("lio.num_neighbors", Between(3, 100));
  a->Check("lio.max_neighbor_distance_m", Positive(100.0));
  a->Check("lio.plane_threshold_m", Positive(10.0));
  a->Check("lio.point_sigma_m", Positive(10.0));
  a->Visit("lio.min_range_m", &min_range, NonNegative(1e3));
  a->Visit("lio.max_range_m", &max_range, Positive(1e3));
  a->Require({"lio.min_range_m", "lio.max_range_m"}, min_range < max_range,
             "lio.min_range_m must be below lio.max_range_m");
  a->Check("lio_scene.name", study::OneOf({"garage", "forest"}));
  a->Check("lio_scene.origin_m", Between(-1e4, 1e4), Exactly(3));
  a->Check("sensors.state.rate_hz", Positive(1e4));
  a->Check("sensors.state.sigma_position_m", NonNegative(10.0));
  a->Check("sensors.state.sigma_position_drift_m", NonNegative(10.0));
  a->Check("sensors.state.position_drift_time_s", Positive(1e4));
  a->Check("sensors.state.sigma_velocity_m_s", NonNegative(10.0));
  a->Check("sensors.state.sigma_attitude_rad", NonNegative(3.2));
  a->Check("sensors.state.sigma_rate_rad_s", NonNegative(10.0));
  a->Check("sensors.state.sigma_rate_bias_rad_s", NonNegative(10.0));
  // The simulated hardware's errors (flight_config.cc): each 0 / off by default.
  for (const std::string imu : {"sensors.imu", "sensors.lidar_imu"}) {
    a->Check(imu + ".gyro_bias_rad_s", Between(-0.5, 0.5), Exactly(3));
    a->Check(imu + ".accel_bias_m_s2", Between(-2.0, 2.0), Exactly(3));
    a->Check(imu + ".gyro_scale_error", Between(-0.1, 0.1), Exactly(3));
    a->Check(imu + ".gyro_g_sensitivity_rad_s_per_m_s2", Between(-0.01, 0.01), Exactly(3));
    a->Check(imu + ".vibration.accel_m_s2", NonNegative(50.0));
    a->Check(imu + ".vibration.gyro_rad_s", NonNegative(5.0));
    a->Check(imu + ".vibration.harmonics", Positive(20.0), study::Lengths(1, 10));
    a->Check(imu + ".vibration.filter_cutoff_hz", NonNegative(10000.0));
  }
  a->Check("sensors.lidar_imu.time_offset_s", Between(-0.01, 0.01));
  a->Check("sensors.lidar.extrinsic_error_rad", Between(-0.2, 0.2), Exactly(3));
  a->Check("sensors.lidar.extrinsic_error_m", Between(-0.1, 0.1), Exactly(3));
  a->Check("sensors.lidar.self_returns");
  a->Check("sensors.lidar.self_return_arm_radius_m", Positive(0.1));
  a->Check("sensors.lidar.self_return_blade_fraction", Between(0.0, 1.0));
  a->Check("sensors.lidar.despun");
  a->Load({"controller", "sensors", "spinner"}, [&] {
    *stack = LoadFlightStackParams(a->config(), vehicle);
    *state = LoadStateSensorParams(a->config());
  });
}

void VisitHoverController(study::Archive* archive, const std::string& prefix,
                          systems::HoverControllerParams* c) {
  study::Archive sub = archive->Sub(prefix);
  study::Archive* a = &sub;
  *c = systems::HoverControllerParams{};  // the gains; the vehicle's values come from its model
  const study::Range gain = NonNegative(1e3), speed = Positive(50.0);  // 1/s, m/s
  a->Visit("position_gain_1_s", &c->position_gain_1_s, gain);
  a->Visit("velocity_gain_1_s", &c->velocity_gain_1_s, gain);
  a->Visit("max_speed_m_s", &c->max_speed_m_s, speed);
  a->Visit("altitude_gain_1_s", &c->altitude_gain_1_s, gain);
  a->Visit("climb_rate_gain_1_s", &c->climb_rate_gain_1_s, gain);
  a->Visit("altitude_integral_gain", &c->altitude_integral_gain, gain);
  a->Visit("max_climb_rate_m_s", &c->max_climb_rate_m_s, speed);
  a->Visit("max_integral_accel_m_s2", &c->max_integral_accel_m_s2, NonNegative(100.0));
  a->Visit("integral_band_m", &c->integral_band_m, Positive(100.0));
  a->Visit("max_tilt_rad", &c->max_tilt_rad, Positive(1.5));
  a->Visit("attitude_frequency_rad_s", &c->attitude_frequency_rad_s, Positive(1e3));
  a->Visit("attitude_damping", &c->attitude_damping, Positive(10.0));
  a->RequireValid({"max_speed_m_s", "max_tilt_rad"}, "the hover controller's own check",
                  [c] { systems::ValidateHoverControllerParams(*c); });
}

FlightParams::FlightParams() = default;
FlightParams::~FlightParams() = default;
FlightParams::FlightParams(const FlightParams&) = default;
FlightParams& FlightParams::operator=(const FlightParams&) = default;

void FlightParams::Serialize(study::Archive* a) {
  VisitSpinner(a, &vehicle);
  VisitFlight(a, vehicle, &stack, &state);
  a->Load({"sensors"}, [&] {
    diagrams::SimulatedVehicleParams sensors;
    LoadSimulatedSensors(a->config(), &sensors);
    imu = sensors.imu;
    lidar_imu = sensors.lidar_imu;
    lidar = sensors.lidar;
    lidar_despun = sensors.lidar_despun;
  });
  VisitReplay(a, &replay);
}

void VisitReplay(study::Archive* a, viewer::ReplayParams* r) {
  a->Visit("replay.enabled", &r->enabled);
  a->Visit("replay.pose_rate_hz", &r->pose_rate_hz, Positive(1e4));
  a->Visit("replay.horizon_rate_hz", &r->horizon_rate_hz, Positive(1e4));
  a->Visit("replay.frame_points", &r->frame_points, Between(2, 1000000));
  a->Visit("replay.map_period_s", &r->map_period_s, Positive(3600.0));
  a->Visit("replay.plan_samples", &r->plan_samples, Between(2, 100000));
}

void VisitTurbulence(study::Archive* a, const std::string& prefix, bool has_enabled,
                     physics::DrydenParams* d) {
  if (has_enabled) {
    a->Visit(prefix + ".enabled", &d->enabled);
  } else {
    d->enabled = true;
  }
  a->Visit(prefix + ".sigma_m_s", &d->sigma_m_s, NonNegative(20.0));
  a->Visit(prefix + ".length_scale_m", &d->length_scale_m, Positive(1e4));
  a->Visit(prefix + ".convection_speed_m_s", &d->convection_speed_m_s, Positive(100.0));
}

FlightParams FlightParams::ForVehicle(const physics::SpinnerParams& v, const study::Config& config) const {
  FlightParams p = *this;
  p.vehicle = v;
  const diagrams::FlightStackParams loaded = LoadFlightStackParams(config, v);  // its model
  p.stack = diagrams::FlightStackParamsFor(loaded.model, physics::SpinnerPlant(v).CalcSteadyYawRate(),
                                           loaded);
  return p;
}

study::OneOf Integrators() { return study::OneOf(systems::IntegratorNames()); }

void IntegratorChoice::Serialize(study::Archive* a) {
  a->Visit("integrator", &name, Integrators());
  if (a->config().Has("step_s")) a->Visit("step_s", &config.step, Positive(0.01));
  if (a->config().Has("rtol")) {
    a->Visit("rtol", &config.variable.rtol, Positive(0.1));
    config.variable.atol = config.variable.rtol;
  }
}

}  // namespace spinner::examples
