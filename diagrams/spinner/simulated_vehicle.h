#pragma once
/// @file
/// The simulated SPINNER: the plant with its air and the sensors the flight stack reads,
/// and the one call that closes the loop through a flight stack (flight_stack.h).
///
/// @code
///              +-> [WindField] --wind--+
///              |                       v
///   rpm_cmd -> [SpinnerPlant] --pose, velocity, acceleration--> [Imu 200 Hz, body-mounted] --> gyro
///                   |  |
///                   |  +--rotor_rpm--> [RpmSensor 500 Hz, 4 ms late] --> rpm_meas
///                   +-----state-----> [StateSensor 200 Hz] --> state_measured   (truth + noise)
/// @endcode
/// The IMU here is the flight controller's (mounted at the CoM, axes along B), not the
/// LiDAR's. Systems are named "plant", "wind", "imu", "rpm_sensor", "state_sensor". Every
/// sensor output depends on discrete state only.
///
/// With a scene (SimulatedVehicleParams::scene), the Mid-360 is added too: "lidar" (Embree,
/// 10 Hz frames) and its built-in IMU "lidar_imu" (200 Hz, at its place in the sensor), the
/// inputs of a flight stack with its own estimator (FlightStackParams::Estimator::kLio):
/// @code
///   [SpinnerPlant] --pose--> [Lidar in scene] --point_cloud-->
///                  --pose, velocity, acceleration--> [Imu: Mid-360's] --imu_stamped-->
/// @endcode
/// The sensors' errors in SimulatedVehicleParams reach only the sensors: an IMU with vibration
/// (ImuVibration) gets the plant's rotor_rpm on its rotor_speed input; the Lidar and the
/// Mid-360's IMU sit on the true mount (LidarTrueMount: the nominal one with lidar's
/// extrinsic_error_*), while SetLioMounts gives the LIO the nominal one; self returns get the
/// vehicle's hubs (rotor_xy_m at hub_height_m) and rotor radius.
///
/// With lidar_despun (the campaign's "same sensor, de-spun": the field of view of a conventional
/// drone), the Mid-360 and its IMU ride on a DespunPlatform "lidar_platform"
/// (systems/sensors/despun_platform.h) that a motor turns against the spin, R_BP = R_z(-psi)
/// with psi' = w_B,z, so that the sensor's yaw stays (nearly) fixed in the world:
/// @code
///   [SpinnerPlant] --pose, velocity, acceleration--> [DespunPlatform] --P's pose--> [Lidar in scene]
///                                                          |  --P's pose, velocity, acceleration--> [Imu: Mid-360's]
///                                                          +--encoder (psi, psi')--> (stack.lidar_encoder)
/// @endcode
/// Both sit on P where they sit on B without it (X_PS = X_BS, X_PI = X_BI, errors included):
/// P's origin is B's. The flight stack must then be built with FlightStackParams::lidar_despun
/// (its LIO estimates P, and the encoder turns that into B's state); ConnectFlightStack throws
/// otherwise. lidar_despun needs the LiDAR (a scene) and excludes self returns (the arms and
/// rotors turn about the sensor then, which the Lidar's self-return model, fixed in its pose's
/// frame, does not do): AddSimulatedVehicle throws std::invalid_argument for either. An IMU
/// with vibration on P sees the rotors' vibration in P's axes (its rotating vector's phase off
/// by psi: a frequency shift of the spin rate, ~1.5 Hz against the rotors' 270 Hz and up).

#include <cstdint>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/physics/wind_field.h"
#include "spinner/physics/scene.h"
#include "spinner/systems/estimators/lidar_inertial_odometry.h"
#include "spinner/systems/sensors/despun_platform.h"
#include "spinner/systems/sensors/imu.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/sensors/rpm_sensor.h"
#include "spinner/systems/sensors/state_sensor.h"

namespace spinner::diagrams {

struct SimulatedVehicleParams {
  physics::SpinnerParams vehicle;
  physics::WindFieldParams wind;  ///< still air by default
  systems::ImuParams imu = BodyImuParams();
  systems::RpmSensorParams rpm;
  systems::StateSensorParams state;
  /// Seeds every noise source (wind turbulence, IMUs, RPM, state, LiDAR) with its own stream.
  std::uint64_t seed = 1;
  /// The world the LiDAR sees; null: no LiDAR. Must outlive the diagram.
  const physics::Scene* scene = nullptr;
  systems::LidarParams lidar;
  /// The Mid-360's IMU; its mount is set from `lidar`'s (SetMid360ImuMount).
  systems::ImuParams lidar_imu;
  /// The Mid-360 and its IMU on a platform counter-rotated against the spin (the file comment).
  bool lidar_despun = false;

  /// ImuParams defaults with the mount at the CoM along B (the FCU's IMU).
  static systems::ImuParams BodyImuParams();
};

struct SimulatedVehicle {
  physics::SpinnerPlant* plant = nullptr;
  physics::WindField* wind = nullptr;
  systems::Imu* imu = nullptr;
  systems::RpmSensor* rpm_sensor = nullptr;
  systems::StateSensor* state_sensor = nullptr;
  systems::Lidar* lidar = nullptr;      ///< null without a scene
  systems::Imu* lidar_imu = nullptr;    ///< null without a scene
  systems::DespunPlatform* lidar_platform = nullptr;  ///< null without lidar_despun
};

/// The LIO's mounts for this vehicle's LiDAR and its IMU: X_BI (the Mid-360 IMU's, as
/// AddSimulatedVehicle mounts it) and X_IL = X_BI^-1 X_BS.
void SetLioMounts(const SimulatedVehicleParams& params, systems::estimators::LidarInertialOdometryParams* lio);
/// The same for a Mid-360 at `lidar`'s mount with its IMU (`lidar_imu`'s noise; the mount is
/// SetMid360ImuMount's): what the hardware vehicle's LIO needs too.
void SetLioMounts(const systems::LidarParams& lidar, systems::ImuParams lidar_imu,
                  systems::estimators::LidarInertialOdometryParams* lio);

/// Adds and wires the vehicle (file comment); rpm_cmd is left for the caller.
SimulatedVehicle AddSimulatedVehicle(systems::DiagramBuilder* builder,
                                     const SimulatedVehicleParams& params);

/// Connects the stack's inputs to the vehicle's sensors and its rpm_cmd to the plant: the
/// state sensor to `state`, or, for a stack with its own LIO, the LiDAR and its IMU, and with a
/// de-spun LiDAR the platform's encoder to `lidar_encoder`. Throws std::invalid_argument if the
/// vehicle has no LiDAR then, or if the stack and the vehicle disagree on lidar_despun (a stack
/// with a lidar_encoder input and no platform, or a de-spun LiDAR on a LIO that would take P
/// for B).
void ConnectFlightStack(systems::DiagramBuilder* builder, const SimulatedVehicle& vehicle,
                        const FlightStack& stack);

/// Connects the stack to the plant's true signals instead (ideal sensors: the state, the
/// body rates, the rotor speeds, the accelerometer at the CoM) and its rpm_cmd to the plant:
/// the controller alone, for tests and benchmarks. The plant's wind input is left to the
/// caller.
void ConnectFlightStackToPlant(systems::DiagramBuilder* builder, const physics::SpinnerPlant& plant,
                               const FlightStack& stack);

/// Puts the plant (its own context) in the quasi-static spinning hover at `position_m`:
/// level, yaw 0, at rest but for the steady spin SpinnerPlant::CalcSteadyYawRate(), rotors at
/// CalcHoverTrimRpm for it. Returns the spin rate, rad/s.
double SetTrimmedSpinningHover(const physics::SpinnerPlant& plant, systems::Context* plant_context,
                               const Eigen::Vector3d& position_m);

}  // namespace spinner::diagrams
