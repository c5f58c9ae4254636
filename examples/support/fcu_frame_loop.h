#pragma once
/// @file
/// FcuFrameLoop: spinner-fly's event-driven inner loop. Each datagram that arrives on the FCU's
/// socket wakes the RealtimeExecutor (systems::FdNotifier); the message handler runs the FCU IMU
/// source's update at once and, when it brought a new IMU sample, INDI's update and the motor
/// command -- INDI on every gyro sample rather than on its own period. The hardware vehicle's
/// IMU source and the stack's INDI are then aperiodic (FcuImuSourceParams::periodic,
/// IndiParams::periodic = false).
///
/// Construct it after the executor and before Run(); destroy it after Run() returns (that stops
/// the notifier's thread).

#include <memory>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/realtime/fd_notifier.h"
#include "spinner/diagrams/realtime/realtime_executor.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/hardware_vehicle.h"

namespace spinner::examples {

class FcuFrameLoop {
 public:
  /// `executor` runs `diagram`, which holds `vehicle` and `stack`; all must outlive this.
  FcuFrameLoop(systems::RealtimeExecutor* executor, const systems::Diagram& diagram,
               const diagrams::HardwareVehicle& vehicle, const diagrams::FlightStack& stack);
  ~FcuFrameLoop();
  FcuFrameLoop(const FcuFrameLoop&) = delete;
  FcuFrameLoop& operator=(const FcuFrameLoop&) = delete;

 private:
  std::unique_ptr<systems::FdNotifier> notifier_;
  double imu_samples_ = 0.0;
};

}  // namespace spinner::examples
