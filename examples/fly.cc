// spinner-fly: the hardware application. The flight stack from the same builder the simulated
// studies use (diagrams/spinner/flight_stack.h: trajectory, NMPC, disturbance observer, INDI and
// the LIO), with the hardware vehicle at its edges (diagrams/spinner/hardware_vehicle.h: FCU
// over MAVLink, Mid-360 over Livox SDK2), run by the RealtimeExecutor on CLOCK_MONOTONIC:
//
//   (Livox points, IMU) ~~> [LivoxPointSource, LivoxImuSource] --> [LIO] --state--+
//   (HIGHRES_IMU, ESC_STATUS) ~~> [FcuImuSource, FcuRpmSource] --gyro, accel, rpm--+--> [NMPC, INDI]
//   [FcuMotorSink] <--rpm_cmd--------------------------------------------------------------+
//   [FcuLinkHealth] --> [LinkWatchdog] (gaps: counted, the longest kept)
//   [FcuLinkHealth], estimate --> [FlightSupervisor] --trajectory (the landing)--> [TrajectorySource]
//                                                    --cut--> stop: safe state (motors stopped)
//
// The mission is a hover at flight.hover_position_m for flight.duration_s (the start pose
// defines the map's frame; the LIO starts there, level, spinning at the model's rate), then a
// landing (systems/hardware/flight_supervisor.h): straight down from the estimate at
// flight.landing.descent_speed_m_s to flight.landing.ground_z_m (the map frame's ground) plus
// the landing gear, and the motors cut once the estimate rests there. Against
// spinner-fcu-emulator on loopback (README) it flies the simulated vehicle through the real
// wire protocols. The FCU is heard before it is commanded: no frame from it within
// fcu.first_frame_timeout_s is an error naming its address (exit status 1, nothing armed).
// A gap in the FCU link (no frame for flight.link_timeout_s) is counted and flown through on
// the last commands and estimate (the LIO runs on the Livox link); a gap beyond
// flight.link_hold_s starts the landing, and so does SIGINT/SIGTERM (the operator's end of the
// flight: landing.cause "land requested"); no frame for flight.link_cut_s, a landing not on the
// ground flight.landing.timeout_s after its descent's end, a second signal (or one before the
// FCU was heard) or an exception cut the motors where the vehicle is (the safe state sends
// their stop before exiting).
//
// results.json: stop_reason ("landed", "link lost", "landing timeout", "bad estimate",
// "signal", ...), landing {started, cause, start_s, duration_s, touched_down}, cut {cause,
// time_s}, link {gaps, longest_gap_s}, link_lost {detected, time_s}, hover_rms_m and hover_max_m
// of the *estimate* against the hover point until the landing (the truth is the emulator's), lio {frames,
// skipped, ms median/p99}, nmpc (solves, failures: fallbacks at the real-time limit of one
// period), nmpc_solve_ms and nmpc_over_period (from a log of the NMPC's stats at twice its
// rate), executor (event lateness p50/p99/max, deadline misses, overruns, environment), wire
// counters (every input a block dropped: examples/support/hardware_log.h); CSV of the estimate,
// commands and link health at flight.sample_period_s; replay/ (docs/replay.md) and, with
// viewer.live_port set, the same records live on ws://127.0.0.1:PORT/live (spinner-view --live;
// viewer.live.* counts what was sent and dropped).
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "examples/support/execution_results.h"
#include "examples/support/fcu_frame_loop.h"
#include "examples/support/flight_config.h"
#include "examples/support/hardware_log.h"
#include "examples/support/replay_tap.h"
#include "examples/support/stack_replay.h"
#include "examples/support/spinner_config.h"
#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/realtime/realtime_executor.h"
#include "spinner/diagrams/spinner/hardware_vehicle.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/hardware/flight_supervisor.h"
#include "spinner/systems/hardware/link_watchdog.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/viewer/live_stream_config.h"
#include "spinner/viewer/replay_writer.h"

namespace spinner {
namespace {

using study::Between;
using study::Positive;

constexpr const char* kFlyYaml = R"(fcu:                                     # the flight controller's MAVLink socket
  bind_address: 127.0.0.1
  bind_port: 0                           # 0: ephemeral
  address: 127.0.0.1                     # where the FCU listens
  port: 14550
  signing_key_hex: ""                    # 64 hex digits: sign, and accept only signed frames
  command_rate_hz: 400.0                 # SET_ACTUATOR_CONTROL_TARGET (periodic; plus one per IMU frame)
  first_frame_timeout_s: 2.0             # no frame from the FCU by then: an error, nothing armed
  # true: each arriving datagram wakes the loop (FdNotifier) and the IMU source, INDI and the
  # motor command run at once (INDI on every gyro sample, at imu_rate_hz: the filters' rate);
  # false: the blocks poll and update on their own periods (more latency, bench_fcu_latency).
  event_driven: true
  imu_rate_hz: 200.0                     # the FCU's HIGHRES_IMU rate
livox:                                   # the Mid-360 (Livox SDK2)
  bind_address: 127.0.0.1                # this host: the sockets bind it, and the sensor is told to send to it
  point_port: 56301                      # this host's point-data port (the SDK2's default)
  imu_port: 56401                        # this host's IMU port
  receive_buffer_bytes: 4194304          # the point socket's kernel buffer: ~0.8 s of the Mid-360's datagrams while we are not scheduled
  control: true                          # before flying: discover the sensor, set its hosts and sampling; false: it streams already
  sensor_address: 127.0.0.1              # where the discovery goes: the sensor's IPv4, or a broadcast (255.255.255.255)
  discovery_port: 56000                  # the sensor's discovery port
  discovery_bind_port: 56001             # this host's control-plane ports (0: ephemeral)
  command_bind_port: 56101
  serial: ""                             # only the sensor with this serial (empty: the first that answers)
  timeout_s: 0.2                         # per request; each is sent up to `attempts` times
  attempts: 5
flight:
  hover_position_m: [26.0, 7.5, 1.2]     # the start, and the hover point (map frame)
  duration_s: 15.0
  link_timeout_s: 0.05                   # no FCU frame for this long (10 IMU samples): a gap (counted)
  link_hold_s: 0.5                       # a gap up to this long is flown through; longer: land
  link_cut_s: 2.0                        # no FCU frame this long: cut the motors wherever the vehicle is
  landing:                               # after duration_s, or a gap beyond link_hold_s
    ground_z_m: 0.0                      # the ground's height in the map frame (the start's)
    descent_speed_m_s: 0.4               # the peak speed of the descent
    timeout_s: 2.0                       # not on the ground this long after the descent's end: cut
  sample_period_s: 0.02                  # CSV
  realtime_priority: true                # try SCHED_FIFO and mlockall
)";

// The hardware flies on its own estimate (the LIO), and a solve may take one NMPC period.
const study::StudySpec kSpec{
    "fly",
    "The hardware application: the flight stack (NMPC + INDI on the LIO) on the RealtimeExecutor, talking MAVLink "
    "to the flight controller and Livox SDK2 to the Mid-360 at the configured addresses (spinner-fcu-emulator stands "
    "in for both); hovers at flight.hover_position_m and records the same CSV and results.json as a simulated run.",
    std::string(physics::DefaultSpinnerYaml()) + kFlyYaml + examples::FlightConfigYaml("lio", true) +
        viewer::kLiveStreamConfigYaml};

struct FlyConfig {
  examples::FlightParams flight;
  diagrams::HardwareVehicleParams hw;
  Eigen::Vector3d hover = Eigen::Vector3d::Zero();
  double duration_s = 0, link_timeout_s = 0, sample_s = 0;
  systems::hardware::FlightSupervisorParams supervisor;
  bool event_driven = true, realtime_priority = true, livox_control = true;

  void Serialize(study::Archive* a) {
    viewer::CheckLiveStreamKey(a);
    flight.Serialize(a);
    a->Require("estimator", flight.lio(), "the hardware has no state sensor: fly on lio");
    a->Require("sensors.lidar.despun", !flight.lidar_despun, "the hardware's Mid-360 has no de-spun platform");
    study::Archive f = a->Sub("fcu"), l = a->Sub("livox"), m = a->Sub("flight");
    const study::Range port = Between(0, 65535);  // 0: ephemeral
    f.Visit("bind_address", &hw.fcu.bind_address, study::IpAddress());
    f.Visit("bind_port", &hw.fcu.bind_port, port);
    f.Visit("address", &hw.fcu.remote_address, study::IpAddress());
    f.Visit("port", &hw.fcu.remote_port, Between(1, 65535));
    std::string key;
    f.Visit("signing_key_hex", &key, study::HexBytes(32, true));
    if (!key.empty()) {
      hw.mavlink.signing_key.emplace();
      for (size_t i = 0; i < 32; ++i) (*hw.mavlink.signing_key)[i] = std::stoi(key.substr(2 * i, 2), nullptr, 16);
    }
    f.Visit("command_rate_hz", &hw.motors.rate_hz, Positive(1e4));
    f.Visit("first_frame_timeout_s", &supervisor.first_frame_timeout_s, Positive(600.0));
    f.Visit("event_driven", &event_driven);
    double imu_rate_hz = 0;
    f.Visit("imu_rate_hz", &imu_rate_hz, Positive(1e4));
    if (event_driven) {  // INDI on every gyro sample, at the FCU's IMU rate
      hw.imu.periodic = false;
      flight.stack.indi.periodic = false;
      flight.stack.indi.update_rate_hz = imu_rate_hz;
      f.RequireValid({"imu_rate_hz"}, "INDI's own check at this rate",
                     [&] { systems::ValidateIndiParams(flight.stack.indi); });
    }
    l.Visit("bind_address", &hw.livox_points.bind_address, study::IpAddress());
    hw.livox_imu.bind_address = hw.livox_points.bind_address;
    l.Visit("point_port", &hw.livox_points.bind_port, port);
    l.Visit("imu_port", &hw.livox_imu.bind_port, port);
    l.Visit("receive_buffer_bytes", &hw.livox_points.receive_buffer_bytes, Between(0, 1 << 30));
    l.Visit("control", &livox_control);
    systems::hardware::LivoxControlClientParams& lc = hw.livox_control;
    lc.bind_address = lc.host_address = hw.livox_points.bind_address;
    l.Visit("sensor_address", &lc.discovery_address, study::IpAddress());
    l.Visit("discovery_port", &lc.discovery_port, Between(1, 65535));
    l.Visit("discovery_bind_port", &lc.discovery_bind_port, port);
    l.Visit("command_bind_port", &lc.command_bind_port, port);
    const study::TextRule serial{"up to 16 characters", [](const std::string& text) -> std::string {
                                   return text.size() <= 16 ? "" : "must have at most 16 characters";
                                 }};
    l.Visit("serial", &lc.serial, serial);
    l.Visit("timeout_s", &lc.timeout_s, Positive(60.0));
    l.Visit("attempts", &lc.attempts, Between(1, 100));
    l.RequireValid({"bind_address", "sensor_address", "control"}, "the SDK2 control plane's check (IPv4, and "
                   "bind_address the host's own unicast address)", [&] {
                     if (livox_control) lc.Validate();
                   });
    m.Visit("hover_position_m", &hover, Between(-1e4, 1e4));
    m.Visit("duration_s", &duration_s, Positive(86400.0));
    m.Visit("link_timeout_s", &link_timeout_s, Positive(10.0));
    m.Visit("link_hold_s", &supervisor.hold_s, Positive(60.0));
    m.Visit("link_cut_s", &supervisor.cut_after_s, Positive(600.0));
    m.Require({"link_timeout_s", "link_hold_s", "link_cut_s"},
              link_timeout_s < supervisor.hold_s && supervisor.hold_s < supervisor.cut_after_s,
              "need link_timeout_s < link_hold_s < link_cut_s");
    study::Archive land = m.Sub("landing");
    double ground_z = 0;
    land.Visit("ground_z_m", &ground_z, Between(-1e4, 1e4));
    land.Visit("descent_speed_m_s", &supervisor.descent_speed_m_s, Positive(5.0));
    land.Visit("timeout_s", &supervisor.landing_timeout_s, Positive(600.0));
    land.Require("timeout_s", supervisor.landing_timeout_s > supervisor.ground_settle_s,
                 "must exceed the supervisor's ground settling time (0.3 s)");
    // The vehicle's origin rests the landing gear's height above the ground.
    supervisor.touchdown_z_m = ground_z + a->config().GetDouble("spinner.ground.gear_height_m");
    m.Require({"hover_position_m", "landing.ground_z_m"}, hover.z() > supervisor.touchdown_z_m,
              "the hover point must be above the ground plus the landing gear");
    m.Visit("sample_period_s", &sample_s, Positive(1.0));
    m.Visit("realtime_priority", &realtime_priority);
    hw.motors.max_rpm = flight.vehicle.max_rpm;
    hw.motors.wait_for_first_frame = true;  // heard before commanded
    supervisor.mission_end_s = duration_s;
    flight.stack.trajectory_input = true;   // the supervisor's landing
    hw.imu_source.g_m_s2 = flight.vehicle.gravity_m_s2;
    // The LIO starts at the hover point, level, spinning at the model's rate (the map's frame).
    diagrams::SetLioMounts(systems::LidarParams{}, systems::ImuParams{}, &flight.stack.lio);  // SPINNER's Mid-360
    Eigen::VectorXd x0 = Eigen::VectorXd::Zero(13);
    x0.head<3>() = hover;
    x0[3] = 1.0;
    x0[12] = a->config().GetDouble("controller.nmpc.model_spin_rate_rad_s");
    flight.stack.lio.initial_state = x0;
  }
};

void Run(const study::StudyOptions& options, const FlyConfig& c, study::Results* results) {
  const diagrams::FlightStackParams& stack_params = c.flight.stack;
  const diagrams::HardwareVehicleParams& hw = c.hw;
  const Eigen::Vector3d& hover = c.hover;
  const double duration = c.duration_s, sample_s = c.sample_s;
  const bool event_driven = c.event_driven;
  systems::DiagramBuilder builder;
  const diagrams::HardwareVehicle v = diagrams::AddHardwareVehicle(&builder, hw);  // binds the sockets
  if (c.livox_control) {  // the Mid-360 streams once it is found and set sampling
    const systems::hardware::LivoxControlResult lr = diagrams::StartLivoxSensor(hw, v);
    results->Set("livox_control.serial", lr.device.serial);
    results->Set("livox_control.address", lr.device.ip + ":" + std::to_string(lr.device.command_port));
    results->Set("livox_control.discovery_attempts", lr.discovery_attempts);
    results->Set("livox_control.config_attempts", lr.config_attempts);
    if (!options.quiet()) {
      using systems::hardware::UdpTransport;
      std::printf("spinner-fly: Livox %s at %s:%d sampling, to %s:%d/%d\n", lr.device.serial.c_str(),
                  lr.device.ip.c_str(), lr.device.command_port, hw.livox_control.host_address.c_str(),
                  static_cast<const UdpTransport&>(v.points->transport()).local_port(),
                  static_cast<const UdpTransport&>(v.lidar_imu->transport()).local_port());
    }
  }
  auto trajectory = std::make_shared<systems::planning::HoverTrajectory>(hover);
  const diagrams::FlightStack stack = diagrams::AddFlightStack(&builder, trajectory, stack_params);
  diagrams::ConnectFlightStack(&builder, v, stack);

  namespace hardware = systems::hardware;
  systems::RealtimeExecutor* executor_ptr = nullptr;
  hardware::LinkWatchdogParams wp;
  wp.timeout_s = c.link_timeout_s;
  auto* watchdog = builder.AddNamedSystem<hardware::LinkWatchdog>("link_watchdog", wp);
  builder.Connect(v.link_health->get_link_health_output_port(), watchdog->get_link_health_input_port());
  // The flight's end: the supervisor lands, then cuts; a cut stops the executor (safe state).
  // A signal asks it to land (the executor's on_signal, below, counts them).
  std::atomic<int> signals{0};
  auto* supervisor = builder.AddNamedSystem<hardware::FlightSupervisor>(
      "supervisor", c.supervisor,
      [&](double, hardware::FlightEndCause) {
        if (executor_ptr != nullptr) executor_ptr->Stop();
      },
      [&signals] { return signals.load(std::memory_order_relaxed) > 0; });
  builder.Connect(v.link_health->get_link_health_output_port(), supervisor->get_link_health_input_port());
  builder.Connect(*stack.estimate, supervisor->get_estimate_input_port());
  builder.Connect(supervisor->get_trajectory_output_port(), stack.trajectory->get_trajectory_input_port());
  // The longest flight: the supervisor cuts by the end of the landing's timeout (or link_cut_s
  // into a loss); the executor's duration is only a backstop.
  const hardware::FlightSupervisorParams& sp = c.supervisor;
  const double descent_m = hover.z() - sp.touchdown_z_m + sp.below_ground_m + 2.0;  // 2 m: an estimate that rose
  const double descent_s = 1.875 * (descent_m / sp.descent_speed_m_s + sp.descent_speed_m_s / sp.descent_accel_m_s2);
  const double longest_s = duration + descent_s + sp.landing_timeout_s + sp.cut_after_s + 1.0;
  const examples::HardwareLog log =
      examples::AddHardwareLog(&builder, v, stack, sample_s, longest_s, stack_params.nmpc.rate_hz);
  // replay/ (docs/replay.md): sampled on the loop thread at replay.pose_rate_hz, only encoded
  // there (the ReplayWriter's thread writes the files); the estimate, reference, commanded
  // rotor speeds and horizon -- no truth, and no frames or LIO map (the LIO's filter is its
  // worker's). The wall time of each sample goes to results.json's replay.sample_us.
  std::unique_ptr<examples::StackReplay> replay;
  std::vector<double> replay_us;
  const int live_port = options.config().GetInt("viewer.live_port");  // MakeLiveStream checks it
  if (c.flight.replay.enabled || live_port != 0) {
    replay_us.reserve(static_cast<std::size_t>(std::min(longest_s * c.flight.replay.pose_rate_hz + 16, 1e6)));
    builder.AddNamedSystem<examples::ReplayTap>(
        "replay_tap", 1.0 / c.flight.replay.pose_rate_hz, 0.0, [&replay, &replay_us](double t) {
          if (replay == nullptr) return;
          const auto w0 = std::chrono::steady_clock::now();
          replay->Sample(t, nullptr);
          if (replay_us.size() < replay_us.capacity()) {
            replay_us.push_back(std::chrono::duration<double, std::micro>(std::chrono::steady_clock::now() - w0).count());
          }
        });
  }
  auto diagram = builder.Build();

  systems::RealtimeExecutorOptions eo;
  eo.duration = longest_s;
  eo.try_realtime_priority = eo.lock_memory = c.realtime_priority;
  const systems::hardware::FcuMotorSink* motors = v.motors;
  int stops_sent = 0;
  eo.safe_state = [motors, &stops_sent](const systems::Context& context, systems::StopReason) {
    for (int i = 0; i < 5; ++i) stops_sent += motors->SendStop(context.get_time()) ? 1 : 0;  // a datagram may be lost
  };
  // SIGINT/SIGTERM: the first lands (the supervisor's next update starts the descent); a
  // second, or one while nothing flies yet (or any more), stops here (the safe state).
  eo.on_signal = [&signals, supervisor, &diagram](const systems::Context& root, int) {
    const int n = signals.fetch_add(1, std::memory_order_relaxed) + 1;
    const double mode = supervisor->get_status_output_port().Eval(
        diagram->GetSubsystemContext(*supervisor, root))[hardware::FlightSupervisor::kMode];
    const bool airborne = mode == static_cast<double>(hardware::FlightMode::kFlying) ||
                          mode == static_cast<double>(hardware::FlightMode::kLanding);
    return n >= 2 || !airborne;
  };
  systems::RealtimeExecutor executor(*diagram, eo);
  executor_ptr = &executor;
  std::unique_ptr<viewer::ReplayWriter> replay_writer;
  // The live view (viewer.live_port, docs/replay.md "Live"): the same records, to every
  // connected viewer; Write() only copies into each client's ring (a full one drops).
  std::unique_ptr<viewer::LiveStream> live;
  if (c.flight.replay.enabled || live_port != 0) {
    replay = std::make_unique<examples::StackReplay>(c.flight.replay, *diagram, executor.get_context(), stack,
                                                     std::vector<viewer::RecordSink*>{}, /*read_lio=*/false);
    viewer::ReplayManifest manifest;
    manifest.study = "fly";
    manifest.vehicle = examples::ReplayGeometry(c.flight.vehicle, systems::LidarParams{});
    manifest.layers = replay->Layers();
    if (c.flight.replay.enabled) {
      replay_writer = std::make_unique<viewer::ReplayWriter>(options.out_dir() / "replay", manifest);
      replay->recorder().AddSink(replay_writer.get());
    }
    if (live_port != 0) {
      viewer::ReplayManifest live_manifest = manifest;
      live_manifest.live = true;
      live = viewer::MakeLiveStream(options.config(), viewer::FormatManifest(live_manifest));
      replay->recorder().AddSink(live.get());
      if (!options.quiet()) {
        std::printf("spinner-fly: live view on %s (spinner-view --live %s)\n", live->url().c_str(), live->url().c_str());
        std::fflush(stdout);
      }
    }
  }
  // Event-driven: an arriving FCU datagram runs the IMU source, INDI and the command at once.
  std::unique_ptr<examples::FcuFrameLoop> frame_loop;
  if (event_driven) frame_loop = std::make_unique<examples::FcuFrameLoop>(&executor, *diagram, v, stack);
  if (!options.quiet()) {
    std::printf("spinner-fly: FCU at %s:%d (our port %d), Livox on ports %d/%d; hovering %.1f s, then landing\n",
                hw.fcu.remote_address.c_str(), hw.fcu.remote_port,
                static_cast<const systems::hardware::UdpTransport&>(v.link->transport()).local_port(),
                hw.livox_points.bind_port, hw.livox_imu.bind_port, duration);
    std::fflush(stdout);
  }
  const auto wall0 = std::chrono::steady_clock::now();
  const systems::StopReason reason = executor.Run();
  frame_loop.reset();
  if (live != nullptr) viewer::SetLiveStreamResults(*live, results);
  if (replay != nullptr) {
    results->Set("replay.sample_us.median", replay_us.empty() ? std::nullopt : std::optional(study::Percentile(replay_us, 0.5)));
    results->Set("replay.sample_us.p99", replay_us.empty() ? std::nullopt : std::optional(study::Percentile(replay_us, 0.99)));
    results->Set("replay.sample_us.max", replay_us.empty() ? std::nullopt : std::optional(study::Percentile(replay_us, 1.0)));
  }
  if (replay_writer != nullptr) replay_writer->Finish();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (reason == systems::StopReason::kDuration) {  // the backstop: no safe state was called
    for (int i = 0; i < 5; ++i) stops_sent += motors->SendStop(executor.get_context().get_time()) ? 1 : 0;
  }
  const systems::Context& root = executor.get_context();
  const examples::FlightEnd end = examples::ReadFlightEnd(*supervisor, *watchdog, *diagram, root, reason);
  if (end.cut_cause == hardware::FlightEndCause::kNoFirstFrame) {
    char why[160];
    std::snprintf(why, sizeof(why), " within fcu.first_frame_timeout_s = %g s", c.supervisor.first_frame_timeout_s);
    throw std::runtime_error("spinner-fly: no frame from the FCU at " + hw.fcu.remote_address + ":" +
                             std::to_string(hw.fcu.remote_port) + why +
                             " (is it running, at that address?); no motor was commanded");
  }

  if (end.link_lost) {
    std::printf("spinner-fly: FCU link lost (no frame for more than %.3f s) at t = %.3f s: %s\n",
                end.landing_cause == hardware::FlightEndCause::kLinkLost ? c.supervisor.hold_s : c.supervisor.cut_after_s,
                end.link_lost_s, end.landed ? "landed, motors stopped" : "motors stopped");
  }

  // --- results ------------------------------------------------------------------------------
  examples::SetFlightEndResults(results, end);
  results->Set("safe_state.stop_commands_sent", static_cast<double>(stops_sent));
  const examples::HardwareRecord record =  // the hover: until the landing
      examples::ReadHardwareLog(log, *diagram, root, hover, end.landing_start_s >= 0.0 ? end.landing_start_s : duration,
                                options.out_dir() / "fly.csv");
  const std::vector<double>& err = record.hover_error_m;
  double sum2 = 0, max_e = 0;
  for (double e : err) sum2 += e * e, max_e = std::max(max_e, e);
  results->Set("hover_rms_m", err.empty() ? 0.0 : std::sqrt(sum2 / err.size()));
  results->Set("hover_max_m", max_e);
  const systems::estimators::LioFilter& filter = stack.lio->filter(diagram->GetSubsystemContext(*stack.lio, root));
  results->Set("lio.frames", static_cast<double>(filter.frames_processed()));
  results->Set("lio.frames_skipped", static_cast<double>(filter.frames_skipped()));
  const auto percentile = [&](double q) {  // null without a LIO frame
    return record.lio_ms.empty() ? std::nullopt : std::optional(study::Percentile(record.lio_ms, q));
  };
  results->Set("lio.ms_median", percentile(0.5));
  results->Set("lio.ms_p99", percentile(0.99));
  results->Set("lio.map_points", static_cast<double>(filter.map().size()));
  const Eigen::VectorXd& nmpc =
      stack.nmpc->get_stats_output_port().Eval(diagram->GetSubsystemContext(*stack.nmpc, root));
  results->Set("nmpc.solves", nmpc[systems::NmpcStats::kSolves]);
  results->Set("nmpc.failures", nmpc[systems::NmpcStats::kFailures]);
  study::SetSolveTimeStats(results, "nmpc", record.solve_ms, 1e3 / stack_params.nmpc.rate_hz);  // nmpc_over_period
  examples::SetExecutorResults(results, executor, event_driven);
  examples::SetExecutionGroupResults(results, "executor.groups", executor.Stats().groups);
  examples::SetWireResults(results, v, stack, *diagram, root);
  results->Set("wall_s", wall_s);
  results->AddFigure({"hover_error.png", "fly.csv", "t", {"hover_error_m"}, "Estimated distance from the hover point",
                      "", ""});
  if (!options.quiet()) {
    std::printf("spinner-fly: %s after %.1f s; link gaps %.0f (longest %.3f s); hover RMS %.3f m (estimate), LIO %lld frames, NMPC %.0f solves, "
                "%.0f failures; lateness p99 %.0f us\n",
                end.stop_reason.c_str(), wall_s, end.gaps, end.longest_gap_s, err.empty() ? 0.0 : std::sqrt(sum2 / err.size()),
                static_cast<long long>(filter.frames_processed()), nmpc[systems::NmpcStats::kSolves],
                nmpc[systems::NmpcStats::kFailures], 1e6 * executor.Stats().lateness.p99);
  }
  // A landing, a stop for a lost link or a signal is an orderly end (stop_reason says which).
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
