#include "spinner/diagrams/spinner/simulated_vehicle.h"

#include <stdexcept>

namespace spinner::diagrams {

systems::ImuParams SimulatedVehicleParams::BodyImuParams() {
  systems::ImuParams p;
  p.q_BI = Eigen::Quaterniond::Identity();
  p.p_BI_m = Eigen::Vector3d::Zero();
  return p;
}

SimulatedVehicle AddSimulatedVehicle(systems::DiagramBuilder* builder,
                                     const SimulatedVehicleParams& params) {
  if (builder == nullptr) throw std::invalid_argument("AddSimulatedVehicle: builder is null");
  if (params.lidar_despun && params.scene == nullptr) {
    throw std::invalid_argument(
        "AddSimulatedVehicle: lidar_despun needs the LiDAR (SimulatedVehicleParams::scene is null)");
  }
  if (params.lidar_despun && params.lidar.self_returns.enabled) {
    throw std::invalid_argument("AddSimulatedVehicle: lidar_despun excludes lidar.self_returns (the arms and rotors "
                                "would turn about the de-spun sensor, which the self-return model does not do)");
  }
  SimulatedVehicle v;
  v.plant = builder->AddNamedSystem<physics::SpinnerPlant>("plant", params.vehicle);
  v.wind = builder->AddNamedSystem<physics::WindField>("wind", params.wind, params.seed * 4 + 0);
  systems::ImuParams imu = params.imu;
  imu.seed = params.seed * 4 + 1;
  imu.gravity_W = Eigen::Vector3d(0.0, 0.0, -params.vehicle.gravity_m_s2);
  imu.vibration.spin = params.vehicle.spin;
  v.imu = builder->AddNamedSystem<systems::Imu>("imu", imu);
  systems::RpmSensorParams rpm = params.rpm;
  rpm.seed = params.seed * 4 + 2;
  v.rpm_sensor = builder->AddNamedSystem<systems::RpmSensor>("rpm_sensor", rpm);
  systems::StateSensorParams state = params.state;
  state.seed = params.seed * 4 + 3;
  v.state_sensor = builder->AddNamedSystem<systems::StateSensor>("state_sensor", state);

  builder->Connect(v.plant->get_position_output_port(), v.wind->get_position_input_port());
  builder->Connect(v.wind->get_wind_output_port(), v.plant->get_wind_input_port());
  builder->Connect(v.plant->get_pose_output_port(), v.imu->get_pose_input_port());
  builder->Connect(v.plant->get_velocity_output_port(), v.imu->get_velocity_input_port());
  builder->Connect(v.plant->get_acceleration_output_port(), v.imu->get_acceleration_input_port());
  builder->Connect(v.plant->get_rotor_rpm_output_port(), v.rpm_sensor->get_input_port(0));
  if (v.imu->has_rotor_speed_input_port()) {
    builder->Connect(v.plant->get_rotor_rpm_output_port(), v.imu->get_rotor_speed_input_port());
  }
  builder->Connect(v.plant->get_state_output_port(), v.state_sensor->get_input_port(0));
  if (params.scene != nullptr) {
    systems::LidarParams lidar = params.lidar;
    lidar.seed = params.seed * 4 + (1ull << 40);  // streams apart from the other sensors'
    if (lidar.self_returns.enabled) {
      lidar.self_returns.hubs_B_m.clear();
      for (const Eigen::Vector2d& xy : params.vehicle.rotor_xy_m) {
        lidar.self_returns.hubs_B_m.emplace_back(xy.x(), xy.y(), params.vehicle.hub_height_m);
      }
      lidar.self_returns.rotor_radius_m = params.vehicle.rotor_radius_m;
    }
    v.lidar = builder->AddNamedSystem<systems::Lidar>("lidar", *params.scene, lidar);
    // The IMU is inside the Mid-360: it sits on the housing's true mount (SetLioMounts tells
    // the LIO the nominal one).
    systems::ImuParams lidar_imu = params.lidar_imu;
    Eigen::Vector3d p_BS_true;
    Eigen::Quaterniond q_BS_true;
    systems::LidarTrueMount(lidar, &p_BS_true, &q_BS_true);
    systems::SetMid360ImuMount(p_BS_true, q_BS_true, &lidar_imu);
    lidar_imu.vibration.spin = params.vehicle.spin;
    lidar_imu.seed = params.seed * 4 + (2ull << 40);
    lidar_imu.gravity_W = imu.gravity_W;
    v.lidar_imu = builder->AddNamedSystem<systems::Imu>("lidar_imu", lidar_imu);
    // The frame both ride on: B, or the de-spun platform P (same origin, same mounts).
    const systems::OutputPort* pose = &v.plant->get_pose_output_port();
    const systems::OutputPort* velocity = &v.plant->get_velocity_output_port();
    const systems::OutputPort* acceleration = &v.plant->get_acceleration_output_port();
    if (params.lidar_despun) {
      v.lidar_platform = builder->AddNamedSystem<systems::DespunPlatform>("lidar_platform");
      builder->Connect(*pose, v.lidar_platform->get_pose_input_port());
      builder->Connect(*velocity, v.lidar_platform->get_velocity_input_port());
      builder->Connect(*acceleration, v.lidar_platform->get_acceleration_input_port());
      pose = &v.lidar_platform->get_pose_output_port();
      velocity = &v.lidar_platform->get_velocity_output_port();
      acceleration = &v.lidar_platform->get_acceleration_output_port();
    }
    builder->Connect(*pose, v.lidar->get_pose_input_port());
    builder->Connect(*pose, v.lidar_imu->get_pose_input_port());
    builder->Connect(*velocity, v.lidar_imu->get_velocity_input_port());
    builder->Connect(*acceleration, v.lidar_imu->get_acceleration_input_port());
    if (v.lidar_imu->has_rotor_speed_input_port()) {
      builder->Connect(v.plant->get_rotor_rpm_output_port(), v.lidar_imu->get_rotor_speed_input_port());
    }
  }
  return v;
}

void SetLioMounts(const SimulatedVehicleParams& params, systems::estimators::LidarInertialOdometryParams* lio) {
  SetLioMounts(params.lidar, params.lidar_imu, lio);
}

void SetLioMounts(const systems::LidarParams& lidar, systems::ImuParams imu,
                  systems::estimators::LidarInertialOdometryParams* lio) {
  systems::SetMid360ImuMount(lidar.p_BS_m, lidar.q_BS, &imu);
  lio->q_BI = imu.q_BI;
  lio->p_BI_m = imu.p_BI_m;
  const Eigen::Isometry3d X_BI = Eigen::Translation3d(imu.p_BI_m) * imu.q_BI;
  const Eigen::Isometry3d X_BS = Eigen::Translation3d(lidar.p_BS_m) * lidar.q_BS.normalized();
  lio->filter.X_IL = X_BI.inverse(Eigen::Isometry) * X_BS;
}

void ConnectFlightStack(systems::DiagramBuilder* builder, const SimulatedVehicle& vehicle,
                        const FlightStack& stack) {
  if (stack.lio != nullptr) {
    if (vehicle.lidar == nullptr) {
      throw std::invalid_argument("ConnectFlightStack: the flight stack estimates with LIO but the vehicle has no "
                                  "LiDAR (SimulatedVehicleParams::scene is null)");
    }
    builder->Connect(vehicle.lidar->get_point_cloud_output_port(), *stack.point_cloud);
    builder->Connect(vehicle.lidar_imu->get_imu_stamped_output_port(), *stack.lidar_imu);
    if (stack.lidar_encoder != nullptr) {
      if (vehicle.lidar_platform == nullptr) {
        throw std::invalid_argument("ConnectFlightStack: the flight stack expects a de-spun LiDAR (lidar_despun) but "
                                    "the vehicle's LiDAR is on the body (SimulatedVehicleParams::lidar_despun is "
                                    "false)");
      }
      builder->Connect(vehicle.lidar_platform->get_encoder_output_port(), *stack.lidar_encoder);
    } else if (vehicle.lidar_platform != nullptr) {
      throw std::invalid_argument("ConnectFlightStack: the vehicle's LiDAR is de-spun (lidar_despun) but the flight "
                                  "stack's LIO would take the platform for the body (FlightStackParams::lidar_despun "
                                  "is false)");
    }
  } else {
    builder->Connect(vehicle.state_sensor->get_output_port(0), *stack.state);
  }
  if (stack.gyro != nullptr) builder->Connect(vehicle.imu->get_gyro_output_port(), *stack.gyro);
  if (stack.accel != nullptr)
    builder->Connect(vehicle.imu->get_accel_output_port(), *stack.accel);
  if (stack.rpm_meas != nullptr)
    builder->Connect(vehicle.rpm_sensor->get_output_port(0), *stack.rpm_meas);
  builder->Connect(*stack.rpm_cmd, vehicle.plant->get_rpm_cmd_input_port());
}

void ConnectFlightStackToPlant(systems::DiagramBuilder* builder, const physics::SpinnerPlant& plant,
                               const FlightStack& stack) {
  builder->Connect(plant.get_state_output_port(), *stack.state);
  if (stack.gyro != nullptr)
    builder->Connect(plant.get_angular_velocity_body_output_port(), *stack.gyro);
  if (stack.rpm_meas != nullptr) builder->Connect(plant.get_rotor_rpm_output_port(), *stack.rpm_meas);
  if (stack.accel != nullptr) builder->Connect(plant.get_specific_force_output_port(), *stack.accel);
  builder->Connect(*stack.rpm_cmd, plant.get_rpm_cmd_input_port());
}

double SetTrimmedSpinningHover(const physics::SpinnerPlant& plant, systems::Context* plant_context,
                               const Eigen::Vector3d& position_m) {
  const double spin = plant.CalcSteadyYawRate();
  physics::SpinnerState s;
  s.p_W = position_m;
  s.w_B = Eigen::Vector3d(0.0, 0.0, spin);
  s.rotor_rpm = plant.CalcHoverTrimRpm(spin);
  plant.SetSpinnerState(plant_context, s);
  return spin;
}

}  // namespace spinner::diagrams
