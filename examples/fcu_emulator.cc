// spinner-fcu-emulator: the simulated SPINNER behind the wire protocols of the real drone, so
// that spinner-fly can fly it on loopback (hardware in the loop; issue 8). The vehicle of the
// studies (plant, wind, FCU IMU, ESC telemetry, and with scene: garage the Mid-360 and its IMU
// in physics::MakeGarage) talks
//   MAVLink 2 / UDP as the Kakute H7: sysid 1, compid 1, bound at mavlink.bind_address:bind_port,
//     in:  SET_ACTUATOR_CONTROL_TARGET (rpm_cmd = clamp(controls, 0, 1) spinner.motors.max_rpm)
//     out: HIGHRES_IMU at each IMU sample (200 Hz, FRD, time_usec = sample time), ESC_STATUS
//          500 Hz, HEARTBEAT 1 Hz (MAV_TYPE_TRICOPTER, MAV_AUTOPILOT_GENERIC), to the address
//          the flyer last sent from;
//   Livox SDK2 / UDP as the Mid-360, from ephemeral ports to livox.host_address:point_port and
//     :imu_port: point packets of the 10 Hz frames (streamed one frame late) and IMU packets
//     (200 Hz), the sensor clock being the simulation time in ns.
// systems/hardware/fcu_emulator_blocks.h has the blocks and the fields;
// examples/support/fcu_emulator_runner.h the clock, the arming, lockstep, silence and the end.
//
//   (SET_ACTUATOR_CONTROL_TARGET) ~> [FcuActuatorSource] --rpm_cmd--> [plant, wind, imu, rpm_sensor,
//                                          | status                     lidar, lidar_imu]
//                                          v                               |        |
//                          (MAVLink) <~ [FcuTelemetrySink] <--imu, rpm-----+        |
//                          (Livox)   <~ [LivoxSensorSink]  <--point_cloud, imu------+
//
// On start it prints one line on stdout, {"ready": true, "mavlink_port": P, "pid": N} (P: the
// bound port), and waits, the simulation clock at 0 and the vehicle in the trimmed spinning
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
//     livox.{frames, returns, max_queued_packets}, silence.{at_s, duration_s, applied}, lockstep.steps,
//     realtime.lag_ms.{max, p99, mean, samples}, realtime.speed;
//   fcu_emulator.csv: the true state at csv_rate_hz (t, x, y, z, roll, pitch, tilt, yaw rate,
//     error, rotor rpm, rpm_cmd, failsafe).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <stdexcept>
#include <string>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/study/config_values.h"
#include "examples/support/fcu_emulator_runner.h"
#include "spinner/study/results.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/hardware/fcu_emulator_blocks.h"
#include "spinner/systems/hardware/udp_transport.h"

namespace spinner {
namespace {

using study::Config;
using study::Positive;
using study::Vector3;
namespace hw = systems::hardware;

constexpr const char* kEmulatorYaml = R"(scene: garage     # garage (physics::MakeGarage, default options) | none (no LiDAR)
start_position_m: [26.0, 7.5, 1.2]  # the garage's south aisle, between the pillar rows
lidar_threads: 1                  # ray-casting threads (a frame is cast at its end, in one go)
realtime: true                    # against the wall clock; false: as fast as possible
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
  host_address: 127.0.0.1         # where the flyer listens
  point_port: 56300
  imu_port: 56400
  pace_packets: true              # stream point packets as the sensor does; false: a burst per frame
wind:
  constant_m_s: [0.0, 0.0, 0.0]
  turbulence:
    enabled: false
    sigma_m_s: [0.5, 0.5, 0.3]
    length_scale_m: [50.0, 25.0, 5.0]
    convection_speed_m_s: 2.0
)";

const study::StudySpec& Spec() {
  static const std::string yaml = std::string(physics::DefaultSpinnerYaml()) + kEmulatorYaml;
  static const study::StudySpec spec{
      "fcu-emulator",
      "The simulated SPINNER (plant, FCU IMU, ESC telemetry, Mid-360 and its IMU in a scene) behind the "
      "wire protocols of the real drone: MAVLink 2 over UDP as the Kakute H7, Livox SDK2 over UDP as the "
      "Mid-360, in real time or in lockstep with the flyer's commands, for hardware-in-the-loop tests.",
      yaml};
  return spec;
}

struct EmulatorConfig {
  examples::EmulatorSettings run;
  bool garage = true, pace = true;
  int lidar_threads = 1;
  std::string integrator, mav_address, livox_address;
  int mav_port = 0, point_port = 56300, imu_port = 56400;
};

double NonNegative(const study::Config& c, const std::string& key) {
  const double v = c.GetDouble(key);
  if (!(v >= 0.0)) c.ThrowInvalid(key, "must be >= 0");
  return v;
}
int Port(const study::Config& c, const std::string& key, int min) {
  const int v = c.GetInt(key);
  if (v < min || v > 65535) c.ThrowInvalid(key, "must be a UDP port in " + std::to_string(min) + "..65535");
  return v;
}
std::string Address(const study::Config& c, const std::string& key) {
  const std::string a = c.GetString(key);
  unsigned char buffer[sizeof(in6_addr)];
  if (inet_pton(AF_INET, a.c_str(), buffer) != 1 && inet_pton(AF_INET6, a.c_str(), buffer) != 1) {
    c.ThrowInvalid(key, "must be a numeric IPv4 or IPv6 address, got '" + a + "'");
  }
  return a;
}
EmulatorConfig ReadConfig(const study::Config& c) {
  EmulatorConfig e;
  const std::string scene = c.GetString("scene");
  if (scene != "garage" && scene != "none") c.ThrowInvalid("scene", "must be garage or none, got '" + scene + "'");
  e.garage = scene == "garage";
  e.run.start = study::Vector3(c, "start_position_m");
  e.lidar_threads = c.GetInt("lidar_threads");
  if (e.lidar_threads < 1 || e.lidar_threads > 64) c.ThrowInvalid("lidar_threads", "must be in 1..64");
  if (!(e.run.start.z() > 0.3)) c.ThrowInvalid("start_position_m", "the height must be above 0.3 m");
  e.run.realtime = c.GetBool("realtime");
  e.run.lockstep = c.GetBool("lockstep");
  e.run.lockstep_rate_hz = study::Positive(c, "lockstep_rate_hz");
  e.run.duration_s = NonNegative(c, "duration_s");
  e.run.stop_after_silence_s = NonNegative(c, "stop_after_silence_s");
  e.run.arm_timeout_s = NonNegative(c, "arm_timeout_s");
  e.run.failsafe_timeout_s = study::Positive(c, "failsafe_timeout_s");
  e.integrator = c.GetString("integrator");
  if (e.integrator != "rk4" && e.integrator != "euler") {
    c.ThrowInvalid("integrator", "must be a fixed-step method (rk4 or euler), got '" + e.integrator + "'");
  }
  e.run.step_s = study::Positive(c, "step_s");
  if (e.run.step_s > 0.01) c.ThrowInvalid("step_s", "must be at most 0.01 s");
  // A lockstep period of n >= 2 integrator steps: the commands act one step into it.
  const double steps = 1.0 / (e.run.lockstep_rate_hz * e.run.step_s);
  if (e.run.lockstep && (std::abs(steps - std::round(steps)) > 1e-6 || std::round(steps) < 2.0)) {
    c.ThrowInvalid("lockstep_rate_hz", "its period must be a whole number (>= 2) of step_s");
  }
  if (e.run.stop_after_silence_s > 0.0 && e.run.stop_after_silence_s <= e.run.failsafe_timeout_s) {
    c.ThrowInvalid("stop_after_silence_s", "must exceed failsafe_timeout_s (or be 0: never)");
  }
  e.run.csv_rate_hz = study::Positive(c, "csv_rate_hz");
  e.run.silence_at_s = NonNegative(c, "silence.at_s");
  e.run.silence_s = NonNegative(c, "silence.duration_s");
  e.mav_address = Address(c, "mavlink.bind_address");
  e.mav_port = Port(c, "mavlink.bind_port", 0);
  e.livox_address = Address(c, "livox.host_address");
  e.point_port = Port(c, "livox.point_port", 1);
  e.imu_port = Port(c, "livox.imu_port", 1);
  e.pace = c.GetBool("livox.pace_packets");
  return e;
}

physics::WindFieldParams ReadWind(const study::Config& c) {
  physics::WindFieldParams w;
  w.constant_m_s = study::Vector3(c, "wind.constant_m_s");
  w.dryden.enabled = c.GetBool("wind.turbulence.enabled");
  w.dryden.sigma_m_s = study::Vector3(c, "wind.turbulence.sigma_m_s");
  w.dryden.length_scale_m = study::Vector3(c, "wind.turbulence.length_scale_m");
  w.dryden.convection_speed_m_s = c.GetDouble("wind.turbulence.convection_speed_m_s");
  try {
    physics::ValidateWindFieldParams(w);
  } catch (const std::invalid_argument& error) {
    c.ThrowInvalid("wind", error.what());
  }
  return w;
}

// --- The diagram: the simulated vehicle and the wire blocks ----------------------------------

std::unique_ptr<hw::GatedTransport> Gated(const hw::UdpTransportParams& p,
                                          const std::shared_ptr<hw::TransportGate>& g) {
  return std::make_unique<hw::GatedTransport>(std::make_unique<hw::UdpTransport>(p), g);
}

std::unique_ptr<examples::EmulatorRig> BuildRig(const EmulatorConfig& e, const physics::SpinnerParams& vehicle,
                              const physics::WindFieldParams& wind, const physics::Scene* scene, std::uint64_t seed) {
  auto rig = std::make_unique<examples::EmulatorRig>();
  systems::DiagramBuilder builder;
  diagrams::SimulatedVehicleParams vp;
  vp.vehicle = vehicle;
  vp.wind = wind;
  vp.seed = seed;
  vp.scene = scene;
  vp.lidar.num_threads = e.lidar_threads;
  rig->vehicle = diagrams::AddSimulatedVehicle(&builder, vp);
  rig->spin_rad_s = rig->vehicle.plant->CalcSteadyYawRate();
  rig->trim_rpm = rig->vehicle.plant->CalcHoverTrimRpm(rig->spin_rad_s);

  hw::UdpTransportParams mp;
  mp.bind_address = e.mav_address;
  mp.bind_port = e.mav_port;
  auto udp = std::make_unique<hw::UdpTransport>(mp);
  rig->udp = udp.get();
  auto mav = std::make_unique<hw::GatedTransport>(std::move(udp), rig->gate);
  rig->mav_gate = mav.get();
  hw::MavlinkLinkParams lp;
  lp.system_id = 1;
  lp.component_id = 1;  // MAV_COMP_ID_AUTOPILOT1
  lp.max_datagrams_per_poll = e.run.lockstep ? 1 : 64;
  rig->link = std::make_shared<hw::MavlinkLink>(std::move(mav), lp);

  hw::FcuActuatorSourceParams sp;
  sp.num_rotors = 3;
  sp.max_rpm = vehicle.max_rpm;
  sp.failsafe_timeout_s = e.run.failsafe_timeout_s;
  sp.initial_rpm = rig->trim_rpm;
  sp.poll_link = !e.run.lockstep;
  if (e.run.lockstep) {
    sp.poll_rate_hz = e.run.lockstep_rate_hz;
    sp.offset_s = e.run.step_s;
  }
  rig->source = builder.AddNamedSystem<hw::FcuActuatorSource>("fcu_actuators", rig->link, sp);
  hw::FcuTelemetrySinkParams tp;
  tp.imu_rate_hz = vp.imu.rate_hz;
  tp.esc_rate_hz = vp.rpm.rate_hz;
  rig->telemetry = builder.AddNamedSystem<hw::FcuTelemetrySink>("fcu_telemetry", rig->link, tp);
  const diagrams::SimulatedVehicle& v = rig->vehicle;
  builder.Connect(rig->source->get_rpm_cmd_output_port(), v.plant->get_rpm_cmd_input_port());
  builder.Connect(v.imu->get_imu_stamped_output_port(), rig->telemetry->get_imu_stamped_input_port());
  builder.Connect(v.rpm_sensor->get_rpm_measured_output_port(), rig->telemetry->get_rpm_input_port());
  builder.Connect(rig->source->get_status_output_port(), rig->telemetry->get_status_input_port());
  if (v.lidar != nullptr) {
    hw::UdpTransportParams p;
    p.bind_address = e.livox_address.find(':') == std::string::npos ? "127.0.0.1" : "::1";
    p.remote_address = e.livox_address;
    p.remote_port = e.point_port;
    auto points = Gated(p, rig->gate);
    p.remote_port = e.imu_port;
    auto imu = Gated(p, rig->gate);
    rig->point_gate = points.get();
    rig->imu_gate = imu.get();
    hw::LivoxSensorSinkParams lsp;
    lsp.writer.points_per_second = vp.lidar.points_per_second;
    lsp.frame_rate_hz = vp.lidar.frame_rate_hz;
    lsp.imu_rate_hz = vp.lidar_imu.rate_hz;
    lsp.pace = e.pace;
    rig->livox = builder.AddNamedSystem<hw::LivoxSensorSink>("livox", std::move(points), std::move(imu), lsp);
    builder.Connect(v.lidar->get_point_cloud_output_port(), rig->livox->get_point_cloud_input_port());
    builder.Connect(v.lidar_imu->get_imu_stamped_output_port(), rig->livox->get_imu_stamped_input_port());
  }
  rig->diagram = builder.Build();
  rig->sim = std::make_unique<systems::Simulator>(*rig->diagram);
  systems::IntegratorConfig ic;
  ic.step = e.run.step_s;
  rig->sim->set_integrator(systems::MakeIntegrator(e.integrator, ic));
  systems::Context& root = rig->sim->get_mutable_context();
  rig->plant_context = &rig->diagram->GetMutableSubsystemContext(*v.plant, &root);
  rig->source_context = &rig->diagram->GetSubsystemContext(*rig->source, root);
  diagrams::SetTrimmedSpinningHover(*v.plant, rig->plant_context, e.run.start);
  rig->sim->Initialize();
  return rig;
}

int Run(const study::StudyOptions& options) {
  const study::Config& config = options.config();
  const physics::SpinnerParams vehicle = physics::LoadSpinnerParams(config.Sub("spinner"));
  const EmulatorConfig e = ReadConfig(config);
  const physics::WindFieldParams wind = ReadWind(config);
  physics::Scene scene;
  if (e.garage) scene = physics::MakeGarage(physics::GarageOptions{});
  std::unique_ptr<examples::EmulatorRig> rig = BuildRig(e, vehicle, wind, e.garage ? &scene : nullptr, options.seed());
  examples::InstallStopSignalHandlers();
  std::printf("{\"ready\": true, \"mavlink_port\": %d, \"pid\": %d}\n", rig->udp->local_port(),
              static_cast<int>(getpid()));
  std::fflush(stdout);

  examples::EmulatorRunner runner(rig.get(), e.run);
  if (runner.WaitForArming()) {
    if (e.run.lockstep) {
      runner.RunLockstep();
    } else {
      runner.RunClocked();
    }
  }
  study::Results results;
  runner.Finish(&results, options.out_dir());
  results.Write(options.out_dir(), options.name(), options.seed());
  if (!options.quiet()) std::fprintf(stderr, "spinner-fcu-emulator: stopped (%s)\n", runner.reason().c_str());
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, spinner::Spec(), spinner::Run);
}
