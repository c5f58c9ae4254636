// spinner-fly: the hardware application (issue 8, item 5). The flight stack from the same
// builder the simulated studies use (diagrams/spinner/flight_stack.h: trajectory, NMPC,
// disturbance observer, INDI and the LIO), with the hardware vehicle at its edges
// (diagrams/spinner/hardware_vehicle.h: FCU over MAVLink, Mid-360 over Livox SDK2), run by
// the RealtimeExecutor on CLOCK_MONOTONIC:
//
//   (Livox points, IMU) ~~> [LivoxPointSource, LivoxImuSource] --> [LIO] --state--+
//   (HIGHRES_IMU, ESC_STATUS) ~~> [FcuImuSource, FcuRpmSource] --gyro, accel, rpm--+--> [NMPC, INDI]
//   [FcuMotorSink] <--rpm_cmd--------------------------------------------------------------+
//   [FcuLinkHealth] --> [LinkWatchdog] --loss--> safe state (motors stopped), stop
//
// The mission is a hover at flight.hover_position_m for flight.duration_s (the start pose
// defines the map's frame; the LIO starts there, level, spinning at the model's rate). Against
// spinner-fcu-emulator on loopback (README) it flies the simulated vehicle through the real
// wire protocols. On SIGINT/SIGTERM, a lost FCU link (no frame for flight.link_timeout_s) or
// an exception, the safe state sends the motors' stop before exiting.
//
// results.json: stop_reason, link_lost {detected, time_s, age_s}, hover_rms_m and
// hover_max_m of the *estimate* against the hover point (the truth is the emulator's),
// lio {frames, skipped, ms median/p99}, nmpc (solves, failures, solve_ms), executor (event
// lateness p50/p99/max, deadline misses, overruns, environment), wire counters; CSV of the
// estimate, commands and link health at flight.sample_period_s.
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <vector>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/realtime/fd_notifier.h"
#include "spinner/diagrams/realtime/realtime_executor.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/hardware_vehicle.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"
#include "spinner/study/csv_writer.h"
#include "examples/support/flight_config.h"
#include "spinner/study/results.h"
#include "spinner/study/statistics.h"
#include "spinner/study/study_options.h"
#include "spinner/systems/hardware/link_watchdog.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/primitives/mux.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/vehicle/body_state.h"

namespace spinner {
namespace {

using study::Config;

constexpr const char* kFlyYaml = R"(fcu:                                     # the flight controller's MAVLink socket
  bind_address: 127.0.0.1
  bind_port: 0                           # 0: ephemeral
  address: 127.0.0.1                     # where the FCU listens
  port: 14550
  signing_key_hex: ""                    # 64 hex digits: sign, and accept only signed frames
  command_rate_hz: 400.0                 # SET_ACTUATOR_CONTROL_TARGET (periodic; plus one per IMU frame)
  # true: each arriving datagram wakes the loop (FdNotifier) and the IMU source, INDI and the
  # motor command run at once (INDI on every gyro sample, at imu_rate_hz: the filters' rate);
  # false: the blocks poll and update on their own periods (more latency, bench_fcu_latency).
  event_driven: true
  imu_rate_hz: 200.0                     # the FCU's HIGHRES_IMU rate
livox:                                   # where the Mid-360 sends (this host's ports)
  bind_address: 127.0.0.1
  point_port: 56300
  imu_port: 56400
flight:
  hover_position_m: [26.0, 7.5, 1.2]     # the start, and the hover point (map frame)
  duration_s: 15.0
  link_timeout_s: 0.05                   # no FCU frame for this long (10 IMU samples): lost -> safe state
  sample_period_s: 0.02                  # CSV
  realtime_priority: true                # try SCHED_FIFO and mlockall
)";

// The hardware flies on its own estimate (the LIO), and a solve may take one NMPC period.
const study::StudySpec& Spec() {
  static const study::StudySpec spec{
      "fly",
      "The hardware application: the flight stack (NMPC + INDI on the LIO) on the RealtimeExecutor, "
      "talking MAVLink to the flight controller and Livox SDK2 to the Mid-360 at the configured "
      "addresses (spinner-fcu-emulator stands in for both); hovers at flight.hover_position_m and "
      "records the same CSV and results.json as a simulated run.",
      std::string(physics::DefaultSpinnerYaml()) + kFlyYaml + examples::FlightConfigYaml("lio", true)};
  return spec;
}

int Port(const study::Config& c, const std::string& key, bool allow_zero) {
  const double v = c.GetDouble(key);
  if (!(v >= (allow_zero ? 0 : 1) && v <= 65535 && v == std::floor(v))) {
    c.ThrowInvalid(key, allow_zero ? "must be a port in 0..65535" : "must be a port in 1..65535");
  }
  return static_cast<int>(v);
}

std::optional<systems::hardware::MavlinkSecretKey> SigningKey(const study::Config& c) {
  const std::string hex = c.GetString("fcu.signing_key_hex");
  if (hex.empty()) return std::nullopt;
  if (hex.size() != 64) c.ThrowInvalid("fcu.signing_key_hex", "must be 64 hex digits (a 32-byte key) or empty");
  systems::hardware::MavlinkSecretKey key{};
  for (size_t i = 0; i < 32; ++i) {
    const std::string byte = hex.substr(2 * i, 2);
    if (byte.find_first_not_of("0123456789abcdefABCDEF") != std::string::npos) {
      c.ThrowInvalid("fcu.signing_key_hex", "must be 64 hex digits (a 32-byte key) or empty");
    }
    key[i] = static_cast<std::uint8_t>(std::stoi(byte, nullptr, 16));
  }
  return key;
}

int Run(const study::StudyOptions& options) {
  const study::Config& c = options.config();
  const physics::SpinnerParams vehicle = physics::LoadSpinnerParams(c.Sub("spinner"));
  diagrams::FlightStackParams stack_params = examples::LoadFlightStackParams(c, vehicle);
  if (stack_params.estimator != diagrams::FlightStackParams::Estimator::kLio) {
    c.ThrowInvalid("estimator", "the hardware has no state sensor: fly on lio");
  }
  const auto hover_v = c.GetDoubles("flight.hover_position_m");
  if (hover_v.size() != 3) c.ThrowInvalid("flight.hover_position_m", "needs three numbers");
  const Eigen::Vector3d hover(hover_v[0], hover_v[1], hover_v[2]);
  const double duration = c.GetDouble("flight.duration_s");
  if (!(duration > 0.0)) c.ThrowInvalid("flight.duration_s", "must be positive");
  const double link_timeout = c.GetDouble("flight.link_timeout_s");
  if (!(link_timeout > 0.0)) c.ThrowInvalid("flight.link_timeout_s", "must be positive");
  const double sample_s = c.GetDouble("flight.sample_period_s");
  if (!(sample_s > 0.0)) c.ThrowInvalid("flight.sample_period_s", "must be positive");

  diagrams::HardwareVehicleParams hw;
  hw.fcu.bind_address = c.GetString("fcu.bind_address");
  hw.fcu.bind_port = Port(c, "fcu.bind_port", true);
  hw.fcu.remote_address = c.GetString("fcu.address");
  hw.fcu.remote_port = Port(c, "fcu.port", false);
  hw.mavlink.signing_key = SigningKey(c);
  hw.motors.max_rpm = vehicle.max_rpm;
  hw.motors.rate_hz = c.GetDouble("fcu.command_rate_hz");
  hw.livox_points.bind_address = hw.livox_imu.bind_address = c.GetString("livox.bind_address");
  hw.livox_points.bind_port = Port(c, "livox.point_port", true);
  hw.livox_imu.bind_port = Port(c, "livox.imu_port", true);
  hw.imu_source.g_m_s2 = vehicle.gravity_m_s2;
  const bool event_driven = c.GetBool("fcu.event_driven");
  if (event_driven) {
    hw.imu.periodic = false;
    stack_params.indi.periodic = false;
    stack_params.indi.update_rate_hz = c.GetDouble("fcu.imu_rate_hz");
    try {
      systems::ValidateIndiParams(stack_params.indi);
    } catch (const std::invalid_argument& e) {
      c.ThrowInvalid("fcu.imu_rate_hz", e.what());
    }
  }

  // The LIO starts at the hover point, level, spinning at the model's rate (the map's frame).
  {
    diagrams::SetLioMounts(systems::LidarParams{}, systems::ImuParams{}, &stack_params.lio);  // SPINNER's Mid-360
    vehicle::BodyState x0;
    x0.p_W = hover;
    x0.w_B.z() = c.GetDouble("controller.nmpc.model_spin_rate_rad_s");
    stack_params.lio.initial_state = x0.ToVector();
  }

  systems::DiagramBuilder builder;
  diagrams::HardwareVehicle v;
  try {
    v = diagrams::AddHardwareVehicle(&builder, hw);
  } catch (const std::runtime_error& e) {
    std::fprintf(stderr, "spinner-fly: error: %s\n", e.what());
    return 1;
  }
  auto trajectory = std::make_shared<systems::planning::HoverTrajectory>(hover);
  const diagrams::FlightStack stack = diagrams::AddFlightStack(&builder, trajectory, stack_params);
  diagrams::ConnectFlightStack(&builder, v, stack);

  systems::RealtimeExecutor* executor_ptr = nullptr;
  struct Loss {
    bool detected = false;
    double time_s = 0, age_s = 0;
  } loss;
  systems::hardware::LinkWatchdogParams wp;
  wp.timeout_s = link_timeout;
  auto* watchdog = builder.AddNamedSystem<systems::hardware::LinkWatchdog>(
      "link_watchdog", wp, [&](double t, double age) {
        if (loss.detected) return;
        loss = {true, t, age};
        if (executor_ptr != nullptr) executor_ptr->Stop();
      });
  builder.Connect(v.link_health->get_link_health_output_port(), watchdog->get_link_health_input_port());
  // The log: estimate [13], rpm_cmd [3], link health [4], LIO health.
  constexpr int kLioHealth = systems::estimators::kHealthSize;
  constexpr int kRpmAt = vehicle::BodyState::kSize, kLinkAt = kRpmAt + 3, kLioAt = kLinkAt + 4;
  auto* mux = builder.AddNamedSystem<systems::Mux>(
      "log_mux", std::vector<int>{vehicle::BodyState::kSize, 3, 4, kLioHealth});
  builder.Connect(*stack.estimate, mux->get_input_port(0));
  builder.Connect(*stack.rpm_cmd, mux->get_input_port(1));
  builder.Connect(v.link_health->get_link_health_output_port(), mux->get_input_port(2));
  builder.Connect(stack.lio->get_health_output_port(), mux->get_input_port(3));
  systems::VectorLogOptions lo;
  lo.period = sample_s;
  lo.reserve = static_cast<int>(duration / sample_s) + 16;
  auto* log = builder.AddNamedSystem<systems::VectorLog>("log", 20 + kLioHealth, lo);
  builder.Connect(mux->get_output_port(0), log->get_input_port(0));
  auto diagram = builder.Build();

  systems::RealtimeExecutorOptions eo;
  eo.duration = duration;
  eo.try_realtime_priority = eo.lock_memory = c.GetBool("flight.realtime_priority");
  const systems::hardware::FcuMotorSink* motors = v.motors;
  int stops_sent = 0;
  eo.safe_state = [motors, &stops_sent](const systems::Context& context, systems::StopReason) {
    for (int i = 0; i < 5; ++i) stops_sent += motors->SendStop(context.get_time()) ? 1 : 0;  // a datagram may be lost
  };
  systems::RealtimeExecutor executor(*diagram, eo);
  executor_ptr = &executor;
  // Event-driven: an arriving FCU datagram runs the IMU source, INDI and the command at once.
  std::unique_ptr<systems::FdNotifier> notifier;
  double imu_samples = 0;
  if (event_driven) {
    systems::Context& root = executor.get_mutable_context();
    systems::Context* imu_context = &diagram->GetMutableSubsystemContext(*v.imu, &root);
    systems::Context* indi_context = stack.indi ? &diagram->GetMutableSubsystemContext(*stack.indi, &root) : nullptr;
    const systems::Context* motor_context = &diagram->GetSubsystemContext(*v.motors, root);
    const int id = executor.AddMessageHandler([&, imu_context, indi_context, motor_context](systems::Context&) {
      systems::RunDiscreteUpdateNow(imu_context, [&](const systems::Context& ctx, systems::DiscreteValues* next) {
        v.imu->Update(ctx, next);
      });
      const double count = v.imu->get_sample_count_output_port().Eval(*imu_context)[0];
      if (count > imu_samples) {
        imu_samples = count;
        if (indi_context != nullptr) {
          systems::RunDiscreteUpdateNow(indi_context, [&](const systems::Context& ctx, systems::DiscreteValues* next) {
            stack.indi->Update(ctx, next);
          });
        }
        v.motors->SendCommand(*motor_context);
      }
      notifier->Acknowledge();
    });
    notifier = std::make_unique<systems::FdNotifier>(
        static_cast<const systems::hardware::UdpTransport&>(v.link->transport()).fd(), &executor, id);
  }
  if (!options.quiet()) {
    std::printf("spinner-fly: FCU at %s:%d (our port %d), Livox on ports %d/%d; hovering %.1f s\n",
                hw.fcu.remote_address.c_str(), hw.fcu.remote_port,
                static_cast<const systems::hardware::UdpTransport&>(v.link->transport()).local_port(),
                hw.livox_points.bind_port, hw.livox_imu.bind_port, duration);
    std::fflush(stdout);
  }
  const auto wall0 = std::chrono::steady_clock::now();
  const systems::StopReason reason = executor.Run();
  notifier.reset();
  const double wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  if (loss.detected) std::printf("spinner-fly: FCU link lost at t = %.3f s (no frame for %.3f s): motors stopped\n",
                                 loss.time_s, loss.age_s);

  // --- results ------------------------------------------------------------------------------
  const systems::Context& root = executor.get_context();
  const systems::VectorLogRecord& rec = log->GetLog(diagram->GetSubsystemContext(*log, root));
  study::Results results;
  results.Set("stop_reason", systems::to_string(reason));
  results.Set("link_lost.detected", loss.detected);
  results.Set("link_lost.time_s", loss.time_s);
  results.Set("link_lost.age_s", loss.age_s);
  results.Set("safe_state.stop_commands_sent", static_cast<double>(stops_sent));
  std::vector<double> err, lio_ms;
  double last_frames = 0;
  {
    study::CsvWriter csv(options.out_dir() / "fly.csv",
                            {"t", "est_x_m", "est_y_m", "est_z_m", "rpm_cmd_0", "rpm_cmd_1", "rpm_cmd_2",
                             "link_age_s", "link_frames", "lio_frames", "lio_matched", "lio_ms", "hover_error_m"});
    for (int k = 0; k < rec.num_samples(); ++k) {
      const auto y = rec.value(k);
      const Eigen::Vector3d p = vehicle::BodyState::Position(y);
      const double e = (p - hover).norm();
      const double frames = y[kLioAt + systems::estimators::kHealthFrames];
      if (frames > last_frames) lio_ms.push_back(y[kLioAt + systems::estimators::kHealthWallMs]);
      last_frames = frames;
      if (y[kLioAt + systems::estimators::kHealthInitialized] > 0.5) err.push_back(e);
      csv.AddRow({rec.time(k), p.x(), p.y(), p.z(), y[kRpmAt], y[kRpmAt + 1], y[kRpmAt + 2], y[kLinkAt],
                  y[kLinkAt + 1], frames, y[kLioAt + systems::estimators::kHealthPointsMatched],
                  y[kLioAt + systems::estimators::kHealthWallMs], e});
    }
    csv.Close();
  }
  double sum2 = 0, max_e = 0;
  for (double e : err) sum2 += e * e, max_e = std::max(max_e, e);
  results.Set("hover_rms_m", err.empty() ? 0.0 : std::sqrt(sum2 / err.size()));
  results.Set("hover_max_m", max_e);
  const systems::estimators::LioFilter& filter = stack.lio->filter(diagram->GetSubsystemContext(*stack.lio, root));
  results.Set("lio.frames", static_cast<double>(filter.frames_processed()));
  results.Set("lio.frames_skipped", static_cast<double>(filter.frames_skipped()));
  results.Set("lio.ms_median", study::Percentile(lio_ms, 0.5));
  results.Set("lio.ms_p99", study::Percentile(lio_ms, 0.99));
  results.Set("lio.map_points", static_cast<double>(filter.map().size()));
  const Eigen::VectorXd& nmpc = stack.nmpc->get_stats_output_port().Eval(diagram->GetSubsystemContext(*stack.nmpc, root));
  results.Set("nmpc.solves", nmpc[systems::NmpcStats::kSolves]);
  results.Set("nmpc.failures", nmpc[systems::NmpcStats::kFailures]);
  const systems::RealtimeStats& st = executor.Stats();
  results.Set("executor.lateness_us.p50", 1e6 * st.lateness.p50);
  results.Set("executor.lateness_us.p99", 1e6 * st.lateness.p99);
  results.Set("executor.lateness_us.max", 1e6 * st.lateness.max);
  results.Set("executor.deadline_misses", static_cast<double>(st.deadline_misses));
  results.Set("executor.overruns", static_cast<double>(st.overruns));
  results.Set("executor.max_handler_ms", 1e3 * st.max_handler_duration);
  results.Set("executor.environment", executor.environment().description);
  results.Set("executor.event_driven", event_driven);
  results.Set("executor.message_events", static_cast<double>(st.message_events));
  results.Set("executor.message_latency_us.p99", 1e6 * st.message_latency.p99);
  results.Set("wire.mavlink_frames", static_cast<double>(v.link->frames()));
  results.Set("wire.mavlink_dropped", static_cast<double>(v.link->dropped()));
  results.Set("wire.mavlink_lost", static_cast<double>(v.link->lost()));
  results.Set("wire.command_send_failures", static_cast<double>(v.motors->send_failures()));
  results.Set("wall_s", wall_s);
  study::FigureSpec fig;
  fig.file = "hover_error.png";
  fig.csv = "fly.csv";
  fig.y = {"hover_error_m"};
  fig.title = "Estimated distance from the hover point";
  results.AddFigure(fig);
  results.Write(options.out_dir(), options.name(), options.seed());
  if (!options.quiet()) {
    std::printf("spinner-fly: %s after %.1f s; hover RMS %.3f m (estimate), LIO %lld frames, NMPC %.0f solves, "
                "%.0f failures; lateness p99 %.0f us\n",
                systems::to_string(reason), wall_s, err.empty() ? 0.0 : std::sqrt(sum2 / err.size()),
                static_cast<long long>(filter.frames_processed()), nmpc[systems::NmpcStats::kSolves],
                nmpc[systems::NmpcStats::kFailures], 1e6 * st.lateness.p99);
  }
  return 0;  // a stop for a lost link or a signal is an orderly end (stop_reason says which)
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, spinner::Spec(), spinner::Run);
}
