#pragma once
/// @file
/// The real SPINNER at the diagram's edges: the flight controller over MAVLink and the
/// Mid-360 over Livox SDK2, as blocks a flight stack (flight_stack.h) connects to exactly as
/// it connects to the simulated vehicle (simulated_vehicle.h). Only these blocks and the
/// executor (RealtimeExecutor instead of Simulator) differ between simulation and hardware.
///
/// @code
///   (HIGHRES_IMU) ~~> [FcuImuSource "fcu_imu"] --gyro, accel (B)--> stack.gyro, stack.accel
///   (ESC_STATUS)  ~~> [FcuRpmSource "fcu_rpm"] --rpm--------------> stack.rpm_meas
///   stack.rpm_cmd ---> [FcuMotorSink "fcu_motors"] ~~> (SET_ACTUATOR_CONTROL_TARGET)
///                      [FcuHeartbeatSink "fcu_heartbeat"] ~~> (HEARTBEAT)
///   stack.estimate --> [FcuOdometrySink "fcu_odometry"] ~~> (ODOMETRY: the estimate, for the FCU's log)
///   (any frame)   ~~> [FcuLinkHealth "fcu_link"] --link_health [4]-->
///   (Livox points) ~> [LivoxPointSource "livox_points"] --point_cloud--> stack.point_cloud
///   (Livox IMU)   ~~> [LivoxImuSource "livox_imu"] --imu_stamped-------> stack.lidar_imu
/// @endcode
/// One MavlinkLink (one UDP socket to the FCU) is shared by the FCU blocks; the Livox
/// sources own their sockets (the Mid-360 sends points and IMU to two ports of the host).
/// Every block polls: outputs depend on their state only, so the stack's loop through them
/// has no algebraic loop, and no block waits.

#include <memory>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/systems/hardware/fcu_blocks.h"
#include "spinner/systems/hardware/fcu_odometry_sink.h"
#include "spinner/systems/hardware/livox_sources.h"
#include "spinner/systems/hardware/mavlink_link.h"
#include "spinner/systems/hardware/udp_transport.h"

namespace spinner::diagrams {

struct HardwareVehicleParams {
  /// The FCU's MAVLink socket: our bind address/port and the FCU's address.
  systems::hardware::UdpTransportParams fcu;
  systems::hardware::MavlinkLinkParams mavlink;
  systems::hardware::FcuImuSourceParams imu;
  systems::hardware::FcuRpmSourceParams rpm;
  systems::hardware::FcuMotorSinkParams motors;
  systems::hardware::FcuHeartbeatSinkParams heartbeat;
  systems::hardware::FcuLinkHealthParams link_health;
  systems::hardware::FcuOdometrySinkParams odometry;
  /// Where the Mid-360 sends points and IMU (its host ports; 56300 and 56400 by default).
  systems::hardware::UdpTransportParams livox_points{"0.0.0.0", 56300, "", 0};
  systems::hardware::UdpTransportParams livox_imu{"0.0.0.0", 56400, "", 0};
  systems::hardware::LivoxPointSourceParams point_source;
  systems::hardware::LivoxImuSourceParams imu_source;
  /// false: no Livox blocks (a stack flying on an external estimate).
  bool livox = true;
};

struct HardwareVehicle {
  std::shared_ptr<systems::hardware::MavlinkLink> link;
  systems::hardware::FcuImuSource* imu = nullptr;
  systems::hardware::FcuRpmSource* rpm = nullptr;
  systems::hardware::FcuMotorSink* motors = nullptr;
  systems::hardware::FcuHeartbeatSink* heartbeat = nullptr;
  systems::hardware::FcuLinkHealth* link_health = nullptr;
  systems::hardware::FcuOdometrySink* odometry = nullptr;
  systems::hardware::LivoxPointSource* points = nullptr;  ///< null without livox
  systems::hardware::LivoxImuSource* lidar_imu = nullptr;  ///< null without livox
};

/// Opens the sockets and adds the blocks (file comment). Throws std::runtime_error naming the
/// address if a socket cannot be bound, std::invalid_argument from the blocks' parameter checks.
HardwareVehicle AddHardwareVehicle(systems::DiagramBuilder* builder, const HardwareVehicleParams& params);

/// Connects the stack's inputs to the vehicle's sources, its rpm_cmd to the motor sink and its
/// estimate to the odometry sink.
/// Throws std::invalid_argument if the stack estimates with LIO and the vehicle has no Livox
/// blocks, or the stack expects an external state or a de-spun LiDAR's encoder (neither
/// available from this vehicle).
void ConnectFlightStack(systems::DiagramBuilder* builder, const HardwareVehicle& vehicle, const FlightStack& stack);

}  // namespace spinner::diagrams
