// spinner-fcu-emulator: the simulated SPINNER behind the wire protocols of the real drone, so
// that spinner-fly can fly it on loopback (hardware in the loop). The vehicle of the
// studies (plant, wind, FCU IMU, ESC telemetry, and with scene: garage the Mid-360 and its IMU
// in physics::MakeGarage) talks
//   MAVLink 2 / UDP as the Kakute H7: sysid 1, compid 1, bound at mavlink.bind_address:bind_port,
//     in:  SET_ACTUATOR_CONTROL_TARGET (rpm_cmd = clamp(controls, 0, 1) spinner.motors.max_rpm)
//     out: HIGHRES_IMU at each IMU sample (200 Hz, FRD, time_usec = sample time), ESC_STATUS
//          500 Hz, HEARTBEAT 1 Hz (MAV_TYPE_TRICOPTER, MAV_AUTOPILOT_GENERIC), to the address
//          the flyer last sent from;
//   Livox SDK2 / UDP as the Mid-360: with livox.control (the default) the SDK2 control plane
//     on livox.bind_address -- discovery on discovery_port (the Mid-360's 56000), commands on
//     command_port (56100): the host sets where points and IMU go and the work mode -- and the
//     data only while the work mode is sampling; without it, data from the start. The data go
//     from ephemeral ports to the configured host (before any configuration, and without the
//     control plane: livox.host_address:point_port and :imu_port, the host's 56301 and 56401):
//     point packets of the 10 Hz frames and IMU packets (200 Hz), the sensor clock being the
//     simulation time in ns. The LiDAR is cast in chunks at livox.chunk_rate_hz (1 kHz: its
//     pose samples), each packet sent as soon as its last point is cast (0: whole frames at
//     their end, streamed one frame late).
// systems/hardware/fcu_emulator_blocks.h has the blocks and the fields;
// examples/support/fcu_emulator_runner.h the rig, the clock, the arming, lockstep, silence and
// the end.
//
//   (SET_ACTUATOR_CONTROL_TARGET) ~> [FcuActuatorSource] --rpm_cmd--> [plant, wind, imu, rpm_sensor,
//                                          | status                     lidar, lidar_imu]
//                                          v                               |        |
//                          (MAVLink) <~ [FcuTelemetrySink] <--imu, rpm-----+        |
//                          (Livox)   <~ [LivoxSensorSink]  <--point_cloud, imu------+
//
// On start it prints one line on stdout, {"ready": true, "mavlink_port": P, "pid": N} (P: the
// bound port; with the control plane also "livox_discovery_port" and "livox_command_port"),
// and waits, the simulation clock at 0 and the vehicle in the trimmed spinning
// hover at start_position_m, for the first valid actuator command (armed). It runs in real
// time, as fast as possible (realtime: false) or in lockstep (lockstep: true) until duration_s,
// SIGINT/SIGTERM or stop_after_silence_s without commands, and then writes (exit status 0)
//   results.json: end_reason, mode, armed, simulated_s, wall_s, start_position_m, trim.{yaw_rate_rad_s,
//     rpm}, hover.{interval_s, samples, rms_error_m, max_error_m, last_10s.{window_s, rms_error_m,
//     max_error_m}}, mean_yaw_rate_rad_s, min_altitude_m, max_tilt_deg, crashed, final_position_m,
//     commands.{accepted, rejected}, failsafe.{events, active_at_end, timeout_s},
//     messages.received.{set_actuator_control_target, heartbeat, frames, dropped, lost},
//     messages.{sent, not_sent}.{highres_imu, esc_status, heartbeat, livox_point_packets,
//     livox_imu_packets}, messages.sent.heartbeat_before_arming, messages.muted.{mavlink, livox},
//     livox.{frames, returns, max_queued_packets, frames_idle, imu_idle, timestamp_regressions},
//     livox.send_lag_ms.{min, max, mean} (a point packet's send minus its last point's time, on
//     the simulation clock), livox.control.{enabled,
//     discoveries, configurations, refused, bad_frames, work_mode, point_host, imu_host},
//     silence.{at_s, duration_s, applied}, lockstep.steps, realtime.lag_ms.{max, p99, mean,
//     samples, last}, realtime.lag_bound_ms, realtime.over_bound.{events, samples, max_ms}
//     (how often and how far it fell behind the wall clock by more than lag_bound_ms; each
//     event also prints a warning line on stderr), realtime.{sched_fifo, memory_locked,
//     environment}, realtime.speed;
//   replay/ (docs/replay.md; replay.enabled: false turns it off): the true poses, velocity, body
//     rates and rotor speeds at csv_rate_hz (or replay.pose_rate_hz if lower), written after the run;
//     with viewer.live_port set, the same poses live on ws://127.0.0.1:PORT/live as they are
//     sampled (viewer.live.* counts what was sent and dropped);
//   fcu_emulator.csv: the true state at csv_rate_hz (t, x, y, z, roll, pitch, tilt, yaw rate,
//     error, rotor rpm, rpm_cmd, failsafe).
// GCC 12 reports a false -Wmaybe-uninitialized for a string member of the config (in the
// destructor of RunStudy's value-initialized `T config{}`); nothing here reads one uninitialized.
#if defined(__GNUC__) && !defined(__clang__)
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#endif
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "examples/support/fcu_emulator_runner.h"
#include "examples/support/fcu_emulator_truth.h"
#include "examples/support/flight_config.h"
#include "examples/support/stack_replay.h"
#include "examples/support/spinner_config.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/study/study_options.h"
#include "spinner/viewer/live_stream_config.h"
#include "spinner/viewer/replay_recorder.h"

namespace spinner {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;

constexpr const char* kEmulatorYaml = R"(scene: garage     # garage (physics::MakeGarage, default options) | none (no LiDAR)
start_position_m: [26.0, 7.5, 1.2]  # the garage's south aisle, between the pillar rows
lidar_threads: 1                  # ray-casting threads
realtime: true                    # against the wall clock; false: as fast as possible
realtime_priority: true           # real time: try SCHED_FIFO and mlockall (refused: said in results.json)
lag_bound_ms: 25.0                # behind the wall clock by more: counted and warned (flyer's watchdog: 50 ms)
lockstep: false                   # one command period per received command (overrides realtime)
lockstep_rate_hz: 200.0
duration_s: 0.0                   # simulated; 0: until a signal or the flyer's silence
stop_after_silence_s: 3.0         # wall s without a command after arming; 0: never
arm_timeout_s: 0.0                # wall s to wait for the first command; 0: for ever
failsafe_timeout_s: 0.2           # no valid command this long -> motors stop
integrator: rk4
step_s: 0.001
csv_rate_hz: 50.0
silence:                          # the link-loss test: nothing sent in [at_s, at_s + duration_s)
  at_s: 0.0
  duration_s: 0.0
mavlink:
  bind_address: 127.0.0.1
  bind_port: 14550                # the usual MAVLink UDP port; 0: ephemeral (the ready line says which)
livox:
  host_address: 127.0.0.1         # where the data go until a host configures it (and without control)
  point_port: 56301               # the host's point-data port (the SDK2's default)
  imu_port: 56401                 # the host's IMU port
  control: true                   # the SDK2 control plane: stream only once a host sets sampling
  bind_address: 127.0.0.1         # the control plane's sockets (IPv4)
  discovery_port: 56000           # 0: ephemeral (the ready line says which)
  command_port: 56100             # 0: ephemeral
  serial: SPINNER-MID360        # what the discovery ack reports (up to 16 characters)
  pace_packets: true              # stream point packets as the sensor does; false: a burst per frame
  chunk_rate_hz: 1000.0           # cast the LiDAR at its pose samples, send each packet once cast; 0: whole frames, one frame late
wind:
  constant_m_s: [0.0, 0.0, 0.0]
  turbulence:
    enabled: false
    sigma_m_s: [0.5, 0.5, 0.3]
    length_scale_m: [50.0, 25.0, 5.0]
    convection_speed_m_s: 2.0
)";

const study::StudySpec kSpec{
    "fcu-emulator",
    "The simulated SPINNER (plant, FCU IMU, ESC telemetry, Mid-360 and its IMU in a scene) behind the wire protocols "
    "of the real drone: MAVLink 2 over UDP as the Kakute H7, Livox SDK2 over UDP as the Mid-360, in real time or in "
    "lockstep with the flyer's commands, for hardware-in-the-loop tests.",
    std::string(physics::DefaultSpinnerYaml()) + kEmulatorYaml + std::string(examples::ReplayConfigYaml()) +
        viewer::kLiveStreamConfigYaml};

struct EmulatorConfig {
  physics::SpinnerParams vehicle;
  examples::EmulatorRigParams rig;
  std::string scene;
  physics::WindFieldParams wind;
  viewer::ReplayParams replay;

  void Serialize(study::Archive* a) {
    viewer::CheckLiveStreamKey(a);
    examples::VisitSpinner(a, &vehicle);
    examples::EmulatorSettings& run = rig.run;
    a->Visit("scene", &scene, study::OneOf({"garage", "none"}));
    a->Visit("start_position_m", &run.start, Between(-1e4, 1e4));
    a->Require("start_position_m", run.start.z() > 0.3, "the height must be above 0.3 m");
    a->Visit("lidar_threads", &rig.lidar_threads, Between(1, 64));
    a->Visit("realtime", &run.realtime);
    a->Visit("realtime_priority", &run.realtime_priority);
    a->Visit("lag_bound_ms", &run.lag_bound_ms, Positive(1e4));
    a->Visit("lockstep", &run.lockstep);
    a->Visit("lockstep_rate_hz", &run.lockstep_rate_hz, Positive(1e4));
    a->Visit("duration_s", &run.duration_s, NonNegative(1e6));
    a->Visit("stop_after_silence_s", &run.stop_after_silence_s, NonNegative(3600.0));
    a->Visit("arm_timeout_s", &run.arm_timeout_s, NonNegative(3600.0));
    a->Visit("failsafe_timeout_s", &run.failsafe_timeout_s, Positive(60.0));
    a->Require({"stop_after_silence_s", "failsafe_timeout_s"},
               run.stop_after_silence_s == 0.0 || run.stop_after_silence_s > run.failsafe_timeout_s,
               "stop_after_silence_s must exceed failsafe_timeout_s (or be 0: never)");
    a->Visit("integrator", &rig.integrator, study::OneOf({"rk4", "euler"}));  // fixed-step
    a->Visit("step_s", &run.step_s, Positive(0.01));
    // A lockstep period of n >= 2 integrator steps: the commands act one step into it.
    const double steps = 1.0 / (run.lockstep_rate_hz * run.step_s);
    a->Require({"lockstep_rate_hz", "step_s", "lockstep"},
               !run.lockstep || (std::abs(steps - std::round(steps)) <= 1e-6 && std::round(steps) >= 2.0),
               "the lockstep period must be a whole number (>= 2) of step_s");
    a->Visit("csv_rate_hz", &run.csv_rate_hz, Positive(1e4));
    a->Visit("silence.at_s", &run.silence_at_s, NonNegative(1e6));
    a->Visit("silence.duration_s", &run.silence_s, NonNegative(1e6));
    a->Visit("mavlink.bind_address", &rig.mav_address, study::IpAddress());
    a->Visit("mavlink.bind_port", &rig.mav_port, Between(0, 65535));
    a->Visit("livox.host_address", &rig.livox_address, study::IpAddress());
    a->Visit("livox.point_port", &rig.point_port, Between(1, 65535));
    a->Visit("livox.imu_port", &rig.imu_port, Between(1, 65535));
    a->Visit("livox.pace_packets", &rig.pace);
    a->Visit("livox.control", &rig.livox_control);
    a->Visit("livox.chunk_rate_hz", &rig.lidar_chunk_rate_hz, NonNegative(200000.0));
    const double chunk = rig.lidar_chunk_rate_hz, per_frame = chunk / 10.0, pulses = 200000.0 / chunk;
    a->Require("livox.chunk_rate_hz",
               chunk == 0.0 || (std::abs(per_frame - std::round(per_frame)) < 1e-9 && per_frame >= 1.0 &&
                                std::abs(pulses - std::round(pulses)) < 1e-9),
               "must be 0 or a multiple of the 10 Hz frame rate that divides the 200,000 pulses/s");
    systems::hardware::LivoxSensorControlParams& ls = rig.livox_sensor;
    a->Visit("livox.bind_address", &ls.bind_address, study::IpAddress());
    a->Visit("livox.discovery_port", &ls.discovery_port, Between(0, 65535));
    a->Visit("livox.command_port", &ls.command_port, Between(0, 65535));
    const study::TextRule serial{"up to 16 characters", [](const std::string& text) -> std::string {
                                   return text.size() <= 16 ? "" : "must have at most 16 characters, got " +
                                                                       std::to_string(text.size());
                                 }};
    a->Visit("livox.serial", &ls.serial, serial);
    a->RequireValid({"livox.bind_address", "livox.control"}, "the control plane's check",
                    [&] {
                      if (rig.livox_control) ls.Validate();
                    });
    a->Require({"livox.host_address", "livox.control"},
               !rig.livox_control || rig.livox_address.find(':') == std::string::npos,
               "the SDK2 control plane speaks IPv4: host_address must be an IPv4 address with control: true");
    a->Visit("wind.constant_m_s", &wind.constant_m_s, Between(-50.0, 50.0));
    examples::VisitTurbulence(a, "wind.turbulence", true, &wind.dryden);
    examples::VisitReplay(a, &replay);
  }
};

void Run(const study::StudyOptions& options, const EmulatorConfig& c, study::Results* results) {
  physics::Scene scene;
  if (c.scene == "garage") scene = physics::MakeGarage(physics::GarageOptions{});
  const std::unique_ptr<examples::EmulatorRig> rig = examples::BuildEmulatorRig(
      c.rig, c.vehicle, c.wind, c.scene == "garage" ? &scene : nullptr, options.seed());
  examples::InstallStopSignalHandlers();
  if (rig->livox_control != nullptr) {
    std::printf("{\"ready\": true, \"mavlink_port\": %d, \"livox_discovery_port\": %d, \"livox_command_port\": %d, "
                "\"pid\": %d}\n",
                rig->udp->local_port(), rig->livox_control->discovery_port(), rig->livox_control->command_port(),
                static_cast<int>(getpid()));
  } else {
    std::printf("{\"ready\": true, \"mavlink_port\": %d, \"pid\": %d}\n", rig->udp->local_port(),
                static_cast<int>(getpid()));
  }
  std::fflush(stdout);

  examples::EmulatorRunner runner(rig.get(), c.rig.run);
  // The live view (viewer.live_port): the truth's poses as they are sampled, at
  // replay.pose_rate_hz (at most csv_rate_hz); Write() only copies (a full client ring drops).
  std::unique_ptr<viewer::LiveStream> live;
  std::unique_ptr<viewer::ReplayRecorder> live_recorder;
  if (options.config().GetInt("viewer.live_port") != 0) {
    viewer::ReplayManifest manifest;
    manifest.study = "fcu_emulator";
    manifest.vehicle = examples::ReplayGeometry(c.vehicle, systems::LidarParams{});
    manifest.layers = {{viewer::Layer::kPoses}};
    manifest.live = true;
    live = viewer::MakeLiveStream(options.config(), viewer::FormatManifest(manifest));
    viewer::ReplayParams live_params = c.replay;
    live_params.enabled = true;
    live_recorder = std::make_unique<viewer::ReplayRecorder>(live_params, std::vector<viewer::RecordSink*>{live.get()});
    runner.set_on_sample([&live_recorder](const examples::TruthSample& x) {
      live_recorder->RecordPose(examples::TruthPoseRecord(x));
    });
    std::fprintf(stderr, "spinner-fcu-emulator: live view on %s\n", live->url().c_str());
  }
  if (runner.WaitForArming()) {
    if (c.rig.run.lockstep) {
      runner.RunLockstep();
    } else {
      runner.RunClocked();
    }
  }
  runner.Finish(results, options.out_dir());
  if (live != nullptr) viewer::SetLiveStreamResults(*live, results);
  // replay/: the truth's poses, written after the run.
  examples::WriteTruthReplay(options.out_dir() / "replay", c.replay, examples::ReplayGeometry(c.vehicle, systems::LidarParams{}),
                             runner.truth());
  if (!options.quiet()) std::fprintf(stderr, "spinner-fcu-emulator: stopped (%s)\n", runner.reason().c_str());
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
