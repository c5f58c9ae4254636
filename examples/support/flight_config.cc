#include "examples/support/flight_config.h"

#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "spinner/physics/scene_generators.h"
#include "spinner/systems/estimators/lio_filter.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::examples {
namespace {

constexpr const char* kYaml = R"(controller:
  # What the flight stack believes about the vehicle (vehicle/vehicle_model.h): the plant's
  # nominal values (spinner.*) unless these say otherwise.
  model:
    mass_kg: 0.0                         # the model's mass; 0: the plant's (spinner.airframe.mass_kg)
  model_error:                           # scale factors on the model, 1 = exact, each in [0.5, 2]
    mass: 1.0
    inertia: 1.0                         # every entry of J
    drag: 1.0                            # every entry of D
    thrust_coeff: 1.0                    # k_t
    torque_coeff: 1.0                    # k_y
    motor_time_constant: 1.0             # carried by the model; no controller uses the motor lag
    com_offset_m: [0.0, 0.0, 0.0]        # the believed centre of mass, B from the true one
  nmpc:                                  # systems/controllers/nmpc.h
    rate_hz: 100.0
    horizon_stages: 20                   # paper
    stage_dt_s: 0.05                     # paper
    exact_hessian: false                 # false: Gauss-Newton (cheaper; see bench_nmpc)
    # Wall-clock limit per solve. In virtual time a slow solve delays nothing, so a study
    # allows many periods, so that the machine's load does not decide the flight, and
    # reports the solves over one period (nmpc_over_period: what a flight on hardware would
    # have lost); 0: one period (real time, spinner-fly's default).
    max_solve_time_s: 0.5
    max_iterations: 30
    # Opt-in: use a warm solve stopped by max_iterations as the plan (real-time-iteration
    # style, e.g. with max_iterations 1-2) instead of falling back; false: converged solves only.
    accept_iteration_limit: false
    tolerance: 1.0e-4                    # Ipopt tol (acceptable at 100x)
    # The time from an update to its command acting (actuation + estimation delay): the NMPC
    # plans from the state its model predicts that much later, against the reference shifted
    # as much; 0: from the measured state (no compensation). In [0, the horizon).
    latency_compensation_s: 0.0
    model_spin_rate_rad_s: 9.3           # the model's yaw damping from this spin (30 mm plates)
    q_position: [100.0, 100.0, 800.0]    # Table III
    q_tilt: [60.0, 60.0]
    q_velocity: [1.0, 1.0, 1.0]
    q_tilt_rate: [1.0, 1.0, 1.0]
    q_thrust: [1.0, 1.0, 1.0]
  indi:                                  # systems/controllers/indi.h
    enabled: true                        # false: the NMPC drives the motors (ThrustToRpm)
    update_rate_hz: 500.0
    filter_cutoff_hz: 30.0
    filter_damping: 0.7
  disturbance_observer:                  # systems/controllers/disturbance_observer.h
    enabled: true
    cutoff_hz: 1.0
    max_accel_m_s2: 5.0
  # Graceful degradation between the NMPC and INDI (systems/controllers/command_fallback.h): the
  # last valid plan while the NMPC is late, then hover-hold on the estimate; a descent when the
  # LIO stops registering frames. Nominally a pass-through (spinner-fly: on).
  fallback:
    enabled: false
    stale_after_s: 0.025
    hover_after_s: 0.1
    lio_timeout_s: 0.5
    descend_speed_m_s: 0.3
# What the controllers fly on: state_sensor (truth + estimator-like noise: sensors.state) or
# lio (the stack's own LiDAR-inertial odometry on the simulated Mid-360 and its IMU; nothing
# from the ground truth reaches the controller but the start pose, which defines the map's
# frame). A study without a scene of its own flies in lio_scene then.
estimator: state_sensor
lio:                                     # systems/estimators/lio_filter.h
  scan_leaf_m: 0.3
  map_leaf_m: 0.2
  map_voxel_m: 1.0
  map_radius_m: 60.0
  max_iterations: 4
  num_neighbors: 5
  max_neighbor_distance_m: 1.0
  plane_threshold_m: 0.1
  point_sigma_m: 0.0316                  # FAST-LIO2's LASER_POINT_COV = 0.001 m^2
  min_range_m: 0.4
  max_range_m: 40.0
onboard_map:                             # systems/mapping/onboard_map.h, with estimator: lio
  enabled: false                         # the occupancy map the LIO's frames build (spinner-navigate's onboard planner turns it on)
  resolution_m: 0.2
  window_size_m: [40.0, 40.0, 10.0]      # the rolling window around the vehicle
  inflation_radius_m: 0.45               # the vehicle's radius (0.19 m) + voxel quantization (0.17 m) + tracking
planner:                                 # systems/planning/local_planner.h: when a mission plans on the map
  horizon_m: 10.0                        # the local goal's distance
  replan_period_s: 0.1                   # >= 10 Hz, and at once when new occupancy hits the plan
  latency_s: 0.05                        # a plan takes effect this long after its trigger
  cruise_velocity_m_s: 1.5
  max_velocity_m_s: 2.0
  max_acceleration_m_s2: 3.0
  max_tilt_deg: 35.0
  vertical_band_m: 1.0                   # the search's height margin around start and goal
  heuristic_weight: 1.5                  # weighted A*
  clearance_cost: 1.0                    # extra step cost near the inflated occupancy
  brake_deceleration_m_s2: 2.5
  acceptance_radius_m: 1.5               # a waypoint counts as passed this close (the estimate)
lio_scene:                               # for studies without a scene (spinner-track, -gust)
  name: garage                           # physics/scene_generators.h, default options
  origin_m: [26.0, 7.5, 0.0]             # the study's origin in the garage (an aisle's middle)
sensors:
  state:                                 # systems/sensors/state_sensor.h: the estimate's stand-in
    rate_hz: 200.0
    sigma_position_m: 0.01
    sigma_position_drift_m: 0.02
    position_drift_time_s: 5.0
    sigma_velocity_m_s: 0.02
    sigma_attitude_rad: 0.005236
    sigma_rate_rad_s: 0.005
    sigma_rate_bias_rad_s: 0.002
  # The simulated sensors' imperfections beyond their noise models (systems/sensors/imu.h,
  # lidar.h). Every one is off (0) by default, and none is told to the estimator or the
  # controllers: they are errors of the simulated hardware.
  imu:                                   # the FCU's body IMU (Kakute H7 class; its chip assumed ICM-42688-P)
    # A constant bias on top of the drawn turn-on bias, per axis. ICM-42688-P (TDK DS-000347):
    # gyro ZRO 0.5 deg/s typical (0.0087 rad/s; as tabulated in a CSDN comparison of the
    # datasheets); accel zero-g offset assumed +/-20 mg (0.2 m/s^2), typical of the class.
    gyro_bias_rad_s: [0.0, 0.0, 0.0]
    accel_bias_m_s2: [0.0, 0.0, 0.0]
    gyro_scale_error: [0.0, 0.0, 0.0]    # added to the drawn scale error (0.005 = 0.5 %)
    gyro_g_sensitivity_rad_s_per_m_s2: [0.0, 0.0, 0.0]  # b_g,i += G_i f_i (0.1 deg/s/g = 1.78e-4)
    vibration:                           # per rotor and harmonic, rotating in the rotor plane
      accel_m_s2: 0.0
      gyro_rad_s: 0.0
      harmonics: [1.0, 3.0]              # x rotor frequency: 1 imbalance, 3 blade pass (3-blade 51477)
      # The IMU's own low-pass before its 200 Hz output (2nd-order Butterworth; 0: none, every
      # alias at full amplitude). Assumed: 100 Hz, as the ICM-4xxxx UI filter's default (2nd
      # order, max(400 Hz, ODR) / 4) gives at a 200 Hz output rate.
      filter_cutoff_hz: 100.0
  lidar_imu:                             # the Mid-360's built-in IMU (ICM-40609)
    # ICM-40609-D (TDK DS-000330 rev 1.2, features): gyro sensitivity error +/-0.5 %, offset TC
    # +/-10 mdeg/s/C; accel sensitivity error +/-0.5 %, offset TC +/-0.15 mg/C. Its ZRO and
    # zero-g initial tolerances were not found: assumed +/-0.5 deg/s (0.0087 rad/s) and
    # +/-20 mg (0.2 m/s^2), typical of the class.
    gyro_bias_rad_s: [0.0, 0.0, 0.0]
    accel_bias_m_s2: [0.0, 0.0, 0.0]
    gyro_scale_error: [0.0, 0.0, 0.0]
    gyro_g_sensitivity_rad_s_per_m_s2: [0.0, 0.0, 0.0]
    vibration:
      accel_m_s2: 0.0
      gyro_rad_s: 0.0
      harmonics: [1.0, 3.0]
      filter_cutoff_hz: 100.0
    time_offset_s: 0.0                   # its stamps are t + this: the LiDAR-IMU offset the LIO is not told
  lidar:                                 # the simulated Mid-360
    # The housing's true mount is the nominal one composed with this error (in S); its IMU
    # moves with it. The LIO is told the nominal mount.
    extrinsic_error_rad: [0.0, 0.0, 0.0] # rotation vector
    extrinsic_error_m: [0.0, 0.0, 0.0]
    self_returns: false                  # rays hit the vehicle's own arms and rotor discs
    self_return_arm_radius_m: 0.008      # assumed: the arms as 16 mm tubes, CoM axis to hub
    self_return_blade_fraction: 0.18     # the rotor disc's fraction covered by blades (solidity)
    # The same sensor de-spun: the Mid-360 and its IMU on a platform a motor turns against the
    # spin (systems/sensors/despun_platform.h), its yaw held in the world -- a conventional
    # drone's field of view. The LIO then estimates the platform, and its encoder gives the
    # body's state (flight_stack.h). Needs estimator: lio (without the LIO there is no LiDAR);
    # excludes self_returns.
    despun: false
# Execution groups (diagrams/execution_group.h): the NMPC and the LIO can update off the fast
# chain (trajectory -> INDI -> motors). On hardware (spinner-fly) each runs on a worker thread of
# its own; in a simulation its result is published `latency` after its trigger, so that a study
# flies with the delay the hardware has. latency: none (synchronous, the default), constant
# (latency_s), measured (its own compute time on this machine, times latency_scale; not
# deterministic) or samples (draws from latency_samples_ms, e.g. a hardware run's solve times).
execution:
  nmpc:
    latency: none
    latency_s: 0.005
    latency_scale: 1.0
    latency_samples_ms: []
    priority: 60                         # hardware: the worker's SCHED_FIFO priority (the loop's: 80)
  lio:                                   # above the NMPC: without the LIO's IMU updates the estimate
    latency: none                        # drifts, and every controller flies on it
    latency_s: 0.007
    latency_scale: 1.0
    latency_samples_ms: []
    priority: 65
)";

// replay.*: a section of its own, for spinner-fcu-emulator (no flight stack) too.
constexpr const char* kReplayYaml = R"(# The replay the browser viewer shows (docs/replay.md, viewer/replay_recorder.h): replay/ in the
# study's output folder, the flight's poses, the NMPC's horizon, the LiDAR frames, the maps and
# the plans at these rates.
replay:
  enabled: true                          # false: no replay/ folder
  pose_rate_hz: 100.0                    # the vehicle's true and estimated pose, reference, rotor speeds
  horizon_rate_hz: 20.0                  # the NMPC's predicted horizon, at most this often
  frame_points: 2000                     # the point budget of a LiDAR frame (an even stride through it)
  map_period_s: 1.0                      # the LIO map's growth and the occupancy map's changes
  plan_samples: 40                       # samples along each planned trajectory
)";

template <int N>
Eigen::Matrix<double, N, 1> Fixed(const study::Config& c, const std::string& key) {
  const std::vector<double> v = c.GetDoubles(key);
  if (static_cast<int>(v.size()) != N) c.ThrowInvalid(key, "needs " + std::to_string(N) + " values");
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out[i] = v[static_cast<size_t>(i)];
  return out;
}

int WholeNumber(const study::Config& c, const std::string& key) {
  const double v = c.GetDouble(key);
  if (!(v >= 1.0) || v != static_cast<double>(static_cast<int>(v)))
    c.ThrowInvalid(key, "must be a whole number >= 1");
  return static_cast<int>(v);
}

// A block's "Params: <field> ..." message mapped to the key under `prefix`, if it names one.
[[noreturn]] void Rethrow(const study::Config& c, const std::string& prefix, const std::invalid_argument& e) {
  const std::string what = e.what();
  size_t start = what.find(": ");
  if (start != std::string::npos) {
    start += 2;
    if (what.compare(start, 10, "parameter ") == 0) start += 10;
    const std::string field = what.substr(start, what.find(' ', start) - start);
    if (c.Has(prefix + "." + field)) c.ThrowInvalid(prefix + "." + field, what.substr(start));
  }
  c.ThrowInvalid(prefix, what);
}

}  // namespace

std::string_view FlightConfigYaml() {
  static const std::string yaml = std::string(kYaml) + kReplayYaml;
  return yaml;
}

std::string_view ReplayConfigYaml() { return kReplayYaml; }

std::string FlightConfigYaml(std::string_view estimator, bool real_time) {
  std::string yaml(FlightConfigYaml());
  const auto replace_value = [&yaml](const std::string& key, std::string_view value) {
    const size_t at = yaml.find(key);
    if (at == std::string::npos) throw std::logic_error("FlightConfigYaml: no key '" + key + "'");
    const size_t begin = at + key.size(), end = yaml.find_first_of(" \n", begin);
    yaml.replace(begin, end - begin, value);
  };
  replace_value("\nestimator: ", estimator);
  if (real_time) {
    // On the wall clock: a real-time-iteration NMPC (one Ipopt iteration per period from the
    // shifted warm start: bench_nmpc's fast mode, its tracking within 0.1 % of the converged
    // solve's) with a time limit of two periods (0.02 s: Ipopt's limit is the process's CPU
    // time, which the LIO's thread shares).
    replace_value("max_solve_time_s: ", "0.02");
    replace_value("accept_iteration_limit: ", "true");
    replace_value("max_iterations: ", "1");
    // Its plan takes effect a solve later than the state it starts from: plan from the state
    // predicted one period ahead (uncompensated, 20 ms of latency destabilizes the lemniscate
    // in spinner-track's latency sweep; compensated it flies as with none).
    replace_value("latency_compensation_s: ", "0.01");
    replace_value("  fallback:\n    enabled: ", "true");
    // On the wall clock the NMPC and the LIO run on worker threads (their real latency).
    for (size_t at = yaml.find("    latency: none"); at != std::string::npos; at = yaml.find("    latency: none", at)) {
      yaml.replace(at, 17, "    latency: measured");
    }
  }
  return yaml;
}

vehicle::VehicleModel LoadControllerModel(const study::Config& c,
                                          const physics::SpinnerParams& plant) {
  vehicle::VehicleModel nominal = physics::MakeVehicleModel(plant);
  const std::string mass_key = "controller.model.mass_kg";
  const double mass = c.GetDouble(mass_key);
  if (!(mass >= 0.0)) c.ThrowInvalid(mass_key, "must be positive (or 0: the plant's mass)");
  if (mass > 0.0) nominal.mass_kg = mass;
  vehicle::VehicleModelError error;
  error.mass = c.GetDouble("controller.model_error.mass");
  error.inertia = c.GetDouble("controller.model_error.inertia");
  error.drag = c.GetDouble("controller.model_error.drag");
  error.thrust_coeff = c.GetDouble("controller.model_error.thrust_coeff");
  error.torque_coeff = c.GetDouble("controller.model_error.torque_coeff");
  error.motor_time_constant = c.GetDouble("controller.model_error.motor_time_constant");
  error.com_offset_m = Fixed<3>(c, "controller.model_error.com_offset_m");
  vehicle::VehicleModel model;
  try {
    model = vehicle::ApplyModelError(nominal, error);
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "controller.model_error", e);
  }
  // The scale factors keep every value positive; what can still fail is the whole: a model that
  // cannot hover within the plant's motors, or whose centre of mass is outside the rotors.
  try {
    vehicle::ValidateVehicleModel(model);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    if (what.find("rotor_xy_m") != std::string::npos) {
      c.ThrowInvalid("controller.model_error.com_offset_m",
                     "moves the model's centre of mass out of the rotor triangle (" + what + ")");
    }
    std::string key = "controller.model_error.thrust_coeff";
    if (error.mass != 1.0) {
      key = "controller.model_error.mass";
    } else if (mass > 0.0) {
      key = mass_key;
    }
    std::ostringstream why;
    why << "the model (mass " << model.mass_kg << " kg, k_t " << model.thrust_coeff_n_per_rpm2
        << " N/rpm^2) cannot hover within spinner.motors.max_rpm (" << what << ")";
    c.ThrowInvalid(key, why.str());
  }
  return model;
}

systems::ExecutionGroup LoadExecutionGroup(const study::Config& c, const std::string& block) {
  const std::string key = "execution." + block;
  systems::ExecutionGroup g;
  const std::string kind = c.GetString(key + ".latency");
  if (kind == "none") return g;
  g.name = block;
  g.priority = static_cast<int>(c.GetDouble(key + ".priority"));
  if (kind == "constant") {
    g.latency = systems::LatencyModel::Constant(c.GetDouble(key + ".latency_s"));
  } else if (kind == "measured") {
    g.latency = systems::LatencyModel::Measured(c.GetDouble(key + ".latency_scale"));
  } else if (kind == "samples") {
    std::vector<double> ms = c.GetDoubles(key + ".latency_samples_ms");
    for (double& v : ms) v *= 1e-3;
    g.latency = systems::LatencyModel::Samples(std::move(ms));
  } else {
    c.ThrowInvalid(key + ".latency", "must be none, constant, measured or samples, got '" + kind + "'");
  }
  try {
    systems::ValidateExecutionGroup(g);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    for (const char* field : {"priority", "latency_s", "latency_scale", "latency_samples_ms"}) {
      const std::string f(field);
      const std::string probe = f == "latency_s" ? "constant_s" : f == "latency_scale" ? "scale" : f == "latency_samples_ms" ? "samples_s" : f;
      if (what.find(probe) != std::string::npos) c.ThrowInvalid(key + "." + f, what);
    }
    c.ThrowInvalid(key, what);
  }
  return g;
}

diagrams::FlightStackParams LoadFlightStackParams(const study::Config& c,
                                                  const physics::SpinnerParams& plant) {
  diagrams::FlightStackParams gains;
  systems::NmpcParams& n = gains.nmpc;
  n.rate_hz = c.GetDouble("controller.nmpc.rate_hz");
  n.horizon_stages = WholeNumber(c, "controller.nmpc.horizon_stages");
  n.stage_dt_s = c.GetDouble("controller.nmpc.stage_dt_s");
  n.exact_hessian = c.GetBool("controller.nmpc.exact_hessian");
  n.max_solve_time_s = c.GetDouble("controller.nmpc.max_solve_time_s");
  n.max_iterations = WholeNumber(c, "controller.nmpc.max_iterations");
  n.accept_iteration_limit = c.GetBool("controller.nmpc.accept_iteration_limit");
  n.tolerance = c.GetDouble("controller.nmpc.tolerance");
  n.latency_compensation_s = c.GetDouble("controller.nmpc.latency_compensation_s");
  n.q_position = Fixed<3>(c, "controller.nmpc.q_position");
  n.q_tilt = Fixed<2>(c, "controller.nmpc.q_tilt");
  n.q_velocity = Fixed<3>(c, "controller.nmpc.q_velocity");
  n.q_tilt_rate = Fixed<3>(c, "controller.nmpc.q_tilt_rate");
  n.q_thrust = Fixed<3>(c, "controller.nmpc.q_thrust");
  const double state_rate = c.GetDouble("sensors.state.rate_hz");
  if (!(state_rate > 0.0)) c.ThrowInvalid("sensors.state.rate_hz", "must be positive");
  n.start_offset_s = 1.0 / state_rate;
  gains.use_indi = c.GetBool("controller.indi.enabled");
  gains.indi.update_rate_hz = c.GetDouble("controller.indi.update_rate_hz");
  gains.indi.filter_cutoff_hz = c.GetDouble("controller.indi.filter_cutoff_hz");
  gains.indi.filter_damping = c.GetDouble("controller.indi.filter_damping");
  gains.use_disturbance_observer = c.GetBool("controller.disturbance_observer.enabled");
  gains.disturbance.cutoff_hz = c.GetDouble("controller.disturbance_observer.cutoff_hz");
  gains.disturbance.max_accel_m_s2 = c.GetDouble("controller.disturbance_observer.max_accel_m_s2");
  gains.disturbance.rate_hz = state_rate;
  const std::string estimator = c.GetString("estimator");
  if (estimator == "lio") {
    gains.estimator = diagrams::FlightStackParams::Estimator::kLio;
  } else if (estimator != "state_sensor") {
    c.ThrowInvalid("estimator", "must be state_sensor or lio, got '" + estimator + "'");
  }
  systems::estimators::LioParams& lio = gains.lio.filter;
  lio.scan_leaf_m = c.GetDouble("lio.scan_leaf_m");
  lio.map.leaf_size_m = c.GetDouble("lio.map_leaf_m");
  lio.map.voxel_size_m = c.GetDouble("lio.map_voxel_m");
  lio.map_radius_m = c.GetDouble("lio.map_radius_m");
  lio.max_iterations = WholeNumber(c, "lio.max_iterations");
  lio.num_neighbors = WholeNumber(c, "lio.num_neighbors");
  lio.max_neighbor_distance_m = c.GetDouble("lio.max_neighbor_distance_m");
  lio.plane_threshold_m = c.GetDouble("lio.plane_threshold_m");
  lio.point_sigma_m = c.GetDouble("lio.point_sigma_m");
  lio.min_range_m = c.GetDouble("lio.min_range_m");
  lio.max_range_m = c.GetDouble("lio.max_range_m");
  try {
    systems::estimators::LioFilter check(lio);
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "lio", e);
  }
  gains.lidar_despun = c.GetBool("sensors.lidar.despun");
  if (gains.lidar_despun && estimator != "lio") {
    c.ThrowInvalid("sensors.lidar.despun", "needs estimator: lio (the LiDAR flies only with the LIO, which then "
                                           "estimates the de-spun platform)");
  }
  gains.use_onboard_map = c.GetBool("onboard_map.enabled");
  if (gains.use_onboard_map && estimator != "lio") {
    c.ThrowInvalid("onboard_map.enabled", "needs estimator: lio (the map is built from the LIO's frames)");
  }
  systems::mapping::OccupancyMapParams& map = gains.onboard_map.map;
  map.resolution_m = c.GetDouble("onboard_map.resolution_m");
  const Eigen::Vector3d window = Fixed<3>(c, "onboard_map.window_size_m");
  map.window_size_m = {window.x(), window.y(), window.z()};
  map.inflation_radius_m = c.GetDouble("onboard_map.inflation_radius_m");
  if (gains.use_onboard_map) {
    try {
      systems::mapping::OccupancyMap check(map);
    } catch (const std::invalid_argument& e) {
      Rethrow(c, "onboard_map", e);
    }
  }
  systems::planning::LocalPlannerParams& lp = gains.local_planner;
  lp.horizon_m = c.GetDouble("planner.horizon_m");
  lp.replan_period_s = c.GetDouble("planner.replan_period_s");
  lp.latency_s = c.GetDouble("planner.latency_s");
  lp.trajectory.cruise_velocity_m_s = c.GetDouble("planner.cruise_velocity_m_s");
  lp.trajectory.max_velocity_m_s = c.GetDouble("planner.max_velocity_m_s");
  lp.trajectory.max_acceleration_m_s2 = c.GetDouble("planner.max_acceleration_m_s2");
  lp.trajectory.max_tilt_deg = c.GetDouble("planner.max_tilt_deg");
  lp.trajectory.gravity_m_s2 = plant.gravity_m_s2;
  lp.trajectory.start_escape_radius_m = lp.search.start_escape_radius_m;
  lp.search.vertical_band_m = c.GetDouble("planner.vertical_band_m");
  lp.search.heuristic_weight = c.GetDouble("planner.heuristic_weight");
  lp.search.clearance_cost = c.GetDouble("planner.clearance_cost");
  lp.brake_deceleration_m_s2 = c.GetDouble("planner.brake_deceleration_m_s2");
  gains.mission.acceptance_radius_m = c.GetDouble("planner.acceptance_radius_m");
  try {
    lp.Validate();
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "planner", e);
  }
  if (!(gains.mission.acceptance_radius_m > 0)) c.ThrowInvalid("planner.acceptance_radius_m", "must be positive");
  const double spin = c.GetDouble("controller.nmpc.model_spin_rate_rad_s");
  if (!(spin > 0.0)) c.ThrowInvalid("controller.nmpc.model_spin_rate_rad_s", "must be positive");
  diagrams::FlightStackParams p =
      diagrams::FlightStackParamsFor(LoadControllerModel(c, plant), spin, gains);
  // The planner's thrust limit: what the model believes its three rotors give at max_rpm, with
  // a fifth kept for the controllers (attitude and disturbance rejection on top of the plan).
  p.local_planner.trajectory.max_thrust_acceleration_m_s2 = 0.8 * 3.0 * p.model.max_rotor_thrust_n() / p.model.mass_kg;
  try {
    systems::ValidateNmpcParams(p.nmpc);
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "controller.nmpc", e);
  }
  try {
    systems::ValidateIndiParams(p.indi);
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "controller.indi", e);
  }
  try {
    systems::ValidateDisturbanceObserverParams(p.disturbance);
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "controller.disturbance_observer", e);
  }
  p.use_command_fallback = c.GetBool("controller.fallback.enabled");
  p.fallback.stale_after_s = c.GetDouble("controller.fallback.stale_after_s");
  p.fallback.hover_after_s = c.GetDouble("controller.fallback.hover_after_s");
  p.fallback.lio_timeout_s = c.GetDouble("controller.fallback.lio_timeout_s");
  p.fallback.descend_speed_m_s = c.GetDouble("controller.fallback.descend_speed_m_s");
  p.fallback.nmpc_period_s = 1.0 / p.nmpc.rate_hz;
  try {
    systems::ValidateCommandFallbackParams(p.fallback);
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "controller.fallback", e);
  }
  p.nmpc_group = LoadExecutionGroup(c, "nmpc");
  p.lio_group = LoadExecutionGroup(c, "lio");
  if (!p.lio_group.name.empty() && p.estimator != diagrams::FlightStackParams::Estimator::kLio) {
    c.ThrowInvalid("execution.lio.latency", "needs estimator: lio (there is no LIO to run asynchronously)");
  }
  return p;
}

systems::StateSensorParams LoadStateSensorParams(const study::Config& c) {
  systems::StateSensorParams p;
  p.rate_hz = c.GetDouble("sensors.state.rate_hz");
  p.sigma_position_m = c.GetDouble("sensors.state.sigma_position_m");
  p.sigma_position_drift_m = c.GetDouble("sensors.state.sigma_position_drift_m");
  p.position_drift_time_s = c.GetDouble("sensors.state.position_drift_time_s");
  p.sigma_velocity_m_s = c.GetDouble("sensors.state.sigma_velocity_m_s");
  p.sigma_attitude_rad = c.GetDouble("sensors.state.sigma_attitude_rad");
  p.sigma_rate_rad_s = c.GetDouble("sensors.state.sigma_rate_rad_s");
  p.sigma_rate_bias_rad_s = c.GetDouble("sensors.state.sigma_rate_bias_rad_s");
  try {
    systems::StateSensor check(p);
  } catch (const std::invalid_argument& e) {
    Rethrow(c, "sensors.state", e);
  }
  return p;
}

namespace {

void LoadImuErrors(const study::Config& c, const std::string& prefix, bool time_offset, systems::ImuParams* p) {
  p->gyro.bias = Fixed<3>(c, prefix + ".gyro_bias_rad_s");
  p->accel.bias = Fixed<3>(c, prefix + ".accel_bias_m_s2");
  p->gyro.scale_error = Fixed<3>(c, prefix + ".gyro_scale_error");
  p->gyro_g_sensitivity_rad_s_per_m_s2 = Fixed<3>(c, prefix + ".gyro_g_sensitivity_rad_s_per_m_s2");
  p->vibration.accel_m_s2 = c.GetDouble(prefix + ".vibration.accel_m_s2");
  p->vibration.gyro_rad_s = c.GetDouble(prefix + ".vibration.gyro_rad_s");
  p->vibration.harmonics = c.GetDoubles(prefix + ".vibration.harmonics");
  p->vibration.filter_cutoff_hz = c.GetDouble(prefix + ".vibration.filter_cutoff_hz");
  if (time_offset) p->time_offset_s = c.GetDouble(prefix + ".time_offset_s");
  try {
    systems::Imu check(*p);
  } catch (const std::invalid_argument& e) {
    // The Imu's field names where they differ from the keys'; vibration.* and time_offset_s match.
    const std::string what = e.what();
    for (const auto& [field, key] : {std::pair<const char*, const char*>{"gyro.bias", "gyro_bias_rad_s"},
                                     {"accel.bias", "accel_bias_m_s2"},
                                     {"gyro.scale_error", "gyro_scale_error"}}) {
      if (what.find(std::string("parameter ") + field + " ") != std::string::npos) {
        c.ThrowInvalid(prefix + "." + key, what.substr(what.find(field)));
      }
    }
    Rethrow(c, prefix, e);
  }
}

}  // namespace

void LoadSimulatedSensors(const study::Config& c, diagrams::SimulatedVehicleParams* vehicle) {
  LoadImuErrors(c, "sensors.imu", false, &vehicle->imu);
  LoadImuErrors(c, "sensors.lidar_imu", true, &vehicle->lidar_imu);
  systems::LidarParams& lidar = vehicle->lidar;
  lidar.extrinsic_error_rad = Fixed<3>(c, "sensors.lidar.extrinsic_error_rad");
  lidar.extrinsic_error_m = Fixed<3>(c, "sensors.lidar.extrinsic_error_m");
  lidar.self_returns.enabled = c.GetBool("sensors.lidar.self_returns");
  lidar.self_returns.arm_radius_m = c.GetDouble("sensors.lidar.self_return_arm_radius_m");
  lidar.self_returns.blade_fraction = c.GetDouble("sensors.lidar.self_return_blade_fraction");
  vehicle->lidar_despun = c.GetBool("sensors.lidar.despun");
  if (vehicle->lidar_despun && lidar.self_returns.enabled) {
    c.ThrowInvalid("sensors.lidar.despun", "excludes sensors.lidar.self_returns (the arms and rotors would turn "
                                           "about the de-spun sensor, which the self-return model does not do)");
  }
  try {
    systems::ValidateLidarSelfReturnParams(lidar.self_returns);
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    c.ThrowInvalid(what.find("arm_radius") != std::string::npos ? "sensors.lidar.self_return_arm_radius_m"
                                                                 : "sensors.lidar.self_return_blade_fraction",
                   what);
  }
  if (!(lidar.extrinsic_error_rad.norm() < 3.14159265358979323846)) {
    c.ThrowInvalid("sensors.lidar.extrinsic_error_rad", "must be a rotation vector shorter than pi");
  }
}

void PrepareLioFlight(const physics::Scene& scene, const Eigen::Vector3d& p0_m, double spin_rad_s,
                      diagrams::SimulatedVehicleParams* vehicle, diagrams::FlightStackParams* stack) {
  if (stack->estimator != diagrams::FlightStackParams::Estimator::kLio) return;
  vehicle->scene = &scene;
  diagrams::SetLioMounts(*vehicle, &stack->lio);
  vehicle::BodyState x0;
  x0.p_W = p0_m;
  // The LIO's "body" is the de-spun platform P with lidar_despun: at psi = 0 its pose is B's and
  // its rate R_z(psi) (w_x, w_y, 0) = 0 (despun_platform.h).
  x0.w_B = Eigen::Vector3d(0.0, 0.0, stack->lidar_despun ? 0.0 : spin_rad_s);
  stack->lio.initial_state = x0.ToVector();
}

physics::Scene LoadLioScene(const study::Config& c) {
  const std::string name = c.GetString("lio_scene.name");
  const Eigen::Vector3d origin = Fixed<3>(c, "lio_scene.origin_m");
  std::vector<physics::TriangleMesh> meshes;
  if (name == "garage") {
    meshes = physics::MakeGarageMeshes(physics::GarageOptions{});
  } else if (name == "forest") {
    meshes = physics::MakeForestMeshes(physics::ForestOptions{});
  } else {
    c.ThrowInvalid("lio_scene.name", "must be garage or forest, got '" + name + "'");
  }
  physics::Scene scene;
  for (physics::TriangleMesh& m : meshes) {
    for (Eigen::Vector3f& v : m.vertices) v -= origin.cast<float>();
    scene.AddMesh(std::move(m));
  }
  scene.Commit();
  return scene;
}

}  // namespace spinner::examples
