#pragma once
/// @file
/// How spinner-fcu-emulator (examples/fcu_emulator.cc) runs its diagram: waiting to be armed,
/// then against the wall clock, as fast as possible, or in lockstep with the flyer's commands;
/// the silence window; the end conditions; and what it reports (results.json, the truth CSV).
///
/// @code
///   WaitForArming():  in real time first SCHED_FIFO and mlockall (realtime_priority; before
///                     the clock starts, since locking the scene's memory takes a while); then
///                     poll the link every 0.5 ms (simulation clock at 0); a HEARTBEAT (standby)
///                     a second once the flyer's address is known; returns at the first valid
///                     SET_ACTUATOR_CONTROL_TARGET (armed), on a signal, or after arm_timeout_s
///   RunClocked():     realtime: when the simulation has caught up with the wall clock since
///                       arming (rounded down to step_s), sleep (clock_nanosleep, absolute) to
///                       its next step_s point; otherwise advance to it, at most 10 steps at a
///                       time; lag = elapsed wall time - simulated time after each advance
///                       (an event is handled at most lag + step_s late), accounted by a
///                       RealtimePacer (fcu_emulator_pacing.h): a lag over lag_bound_ms starts
///                       an event, and each event prints a warning line on stderr
///                     not realtime: advance by step_s at a time, no sleeping
///   RunLockstep():    advance to step_s + (k + 1) / lockstep_rate_hz, then read datagrams one
///                     by one until the next actuator command (each step takes exactly one;
///                     the FcuActuatorSource updates at step_s + k / rate and does not poll)
///   every loop:       the emulated Mid-360's control plane is polled (discovery, hosts, work
///                     mode: livox_sensor_control.h); a new host address re-aims the point
///                     and IMU sockets
///   every advance:    the truth is sampled at each k / csv_rate_hz on the way (the simulator
///                     is stopped there), and the gate is closed inside the silence window
///                     (time since arming: wall in real time, simulated otherwise)
///   the end:          simulated duration_s reached (0: never), SIGINT/SIGTERM, or no actuator
///                     command for stop_after_silence_s of wall time (0: never)
/// @endcode
/// The hover metrics (fcu_emulator_truth.h) cover [0, t_end]: the whole armed run, except that
/// a real-time run ended by the flyer's silence ends them at the last command (the wait for the
/// silence is not part of the flight).

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "examples/support/fcu_emulator_pacing.h"
#include "examples/support/fcu_emulator_truth.h"
#include "spinner/study/results.h"
#include "spinner/systems/hardware/fcu_emulator_blocks.h"
#include "spinner/systems/hardware/livox_sensor_control.h"
#include "spinner/systems/hardware/udp_transport.h"

namespace spinner::examples {

struct EmulatorSettings {
  Eigen::Vector3d start = Eigen::Vector3d(26.0, 7.5, 1.2);
  bool realtime = true;
  bool lockstep = false;
  double lockstep_rate_hz = 200.0;
  double duration_s = 0.0;
  double stop_after_silence_s = 3.0;
  double arm_timeout_s = 0.0;
  double failsafe_timeout_s = 0.2;
  double step_s = 1e-3;
  double csv_rate_hz = 50.0;
  double silence_at_s = 0.0, silence_s = 0.0;
  bool realtime_priority = true;  ///< try SCHED_FIFO and mlockall for the real-time loop
  int realtime_priority_level = 70;
  double lag_bound_ms = 25.0;     ///< behind the wall clock by more: an event and a warning
};

/// The built emulator: the diagram and pointers into it (owned by it, or by the link).
struct EmulatorRig {
  std::unique_ptr<systems::Diagram> diagram;
  diagrams::SimulatedVehicle vehicle;
  std::shared_ptr<systems::hardware::TransportGate> gate = std::make_shared<systems::hardware::TransportGate>();
  systems::hardware::UdpTransport* udp = nullptr;  ///< the MAVLink socket
  systems::hardware::GatedTransport *mav_gate = nullptr, *point_gate = nullptr, *imu_gate = nullptr;
  std::shared_ptr<systems::hardware::MavlinkLink> link;
  systems::hardware::FcuActuatorSource* source = nullptr;
  systems::hardware::FcuTelemetrySink* telemetry = nullptr;
  systems::hardware::LivoxSensorSink* livox = nullptr;  ///< null without a scene
  systems::hardware::UdpTransport *point_udp = nullptr, *imu_udp = nullptr;  ///< the Livox data sockets
  /// The emulated Mid-360's control plane (null without a scene or with livox_control false).
  std::unique_ptr<systems::hardware::LivoxSensorControl> livox_control;
  std::uint64_t livox_version = 0;  ///< the control's version the sockets are aimed by
  std::unique_ptr<systems::Simulator> sim;
  systems::Context* plant_context = nullptr;
  const systems::Context* source_context = nullptr;
  double spin_rad_s = 0.0;
  Eigen::Vector3d trim_rpm = Eigen::Vector3d::Zero();
};

/// The wire side of the rig: where the MAVLink socket binds, where the Livox streams go, and
/// the simulation's integrator and LiDAR threads.
struct EmulatorRigParams {
  EmulatorSettings run;
  std::string mav_address = "127.0.0.1", livox_address = "127.0.0.1";
  /// Where the Livox data goes until a host configures it (the sensor's stored host config).
  int mav_port = 14550, point_port = systems::hardware::kLivoxHostPointPort,
      imu_port = systems::hardware::kLivoxHostImuPort;
  /// true: the emulated sensor answers the SDK2 control plane and streams only once a host
  /// has set it sampling; false: it samples from the start (a sensor that boots streaming).
  bool livox_control = true;
  systems::hardware::LivoxSensorControlParams livox_sensor;
  bool pace = true;  ///< stream point packets as the sensor does; false: a burst per frame
  /// > 0: the LiDAR is cast in chunks at this rate (its pose samples; a divisor of its pulse
  /// rate and a multiple of its 10 Hz frame rate), each packet sent once cast; 0: whole frames
  /// at their end, streamed one frame late (fcu_emulator_blocks.h, LivoxSensorSink).
  double lidar_chunk_rate_hz = 1000.0;
  int lidar_threads = 1;
  std::string integrator = "rk4";
};

/// The simulated vehicle (with the Mid-360 in `scene` if not null) behind the FCU's and the
/// LiDAR's wire blocks, in the trimmed spinning hover at run.start, its Simulator initialized:
///   (SET_ACTUATOR_CONTROL_TARGET) ~> [FcuActuatorSource] --rpm_cmd--> [the vehicle]
///   [FcuTelemetrySink] <--imu, rpm, status;  [LivoxSensorSink] <--point_cloud, imu (with a scene)
/// With livox_control, the control plane's sockets are bound too (the sensor idle).
/// @throws std::runtime_error if a socket cannot be bound.
std::unique_ptr<EmulatorRig> BuildEmulatorRig(const EmulatorRigParams& params, const physics::SpinnerParams& vehicle,
                                              const physics::WindFieldParams& wind, const physics::Scene* scene,
                                              std::uint64_t seed);

/// SIGINT and SIGTERM set a flag the runner's loops test (no SA_RESTART: sleeps end at once).
void InstallStopSignalHandlers();

class EmulatorRunner {
 public:
  EmulatorRunner(EmulatorRig* rig, const EmulatorSettings& settings);

  /// See the file comment; false if the wait ended without a command (reason() says why).
  bool WaitForArming();
  void RunClocked();
  void RunLockstep();
  /// The true state sampled so far (at csv_rate_hz).
  const TruthLog& truth() const { return log_; }
  /// Called with each truth sample as it is taken, on the emulator's thread (the live view);
  /// it must not block.
  void set_on_sample(std::function<void(const TruthSample&)> on_sample) { on_sample_ = std::move(on_sample); }
  /// Sets the results' keys (see examples/fcu_emulator.cc) and writes out/fcu_emulator.csv.
  void Finish(study::Results* results, const std::filesystem::path& out);
  /// "duration", "signal", "command_silence" or "arm_timeout".
  const std::string& reason() const { return reason_; }

 private:
  double time() const;
  bool Stop(const char* reason);
  bool Silent(double t_since_arm);
  bool Done();
  void NoteCommands();
  void Advance(double target);
  void Sample();
  void PollLivox();

  EmulatorRig& rig_;
  EmulatorSettings e_;
  TruthLog log_;
  std::function<void(const TruthSample&)> on_sample_;
  RealtimePacer pacer_;
  RealtimeGrant grant_;
  std::string reason_ = "signal";
  bool armed_ = false, silenced_ = false;
  std::uint64_t seen_ = 0, steps_ = 0;
  long long prearm_rejected_ = 0, prearm_heartbeats_ = 0, next_sample_ = 0;
  double wall0_ = 0, last_command_wall_ = 0, last_command_t_ = 0;
};

}  // namespace spinner::examples
