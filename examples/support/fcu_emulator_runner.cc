#include "examples/support/fcu_emulator_runner.h"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <ctime>
#include <string>
#include <utility>
#include <vector>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"

namespace spinner::examples {
namespace {

namespace hw = systems::hardware;

volatile std::sig_atomic_t g_signal = 0;
void OnSignal(int signal) { g_signal = signal; }

double Now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

void SleepUntil(double t) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(std::floor(t));
  ts.tv_nsec = std::min(999999999L, static_cast<long>((t - std::floor(t)) * 1e9));
  clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
}

std::vector<double> Vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

}  // namespace

void InstallStopSignalHandlers() {
  struct sigaction sa {};
  sa.sa_handler = OnSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
}

EmulatorRunner::EmulatorRunner(EmulatorRig* rig, const EmulatorSettings& settings)
    : rig_(*rig), e_(settings), pacer_(settings.step_s, settings.lag_bound_ms) {}

void EmulatorRunner::PollLivox() {
  if (rig_.livox_control == nullptr) return;
  rig_.livox_control->Poll();
  if (rig_.livox_control->version() == rig_.livox_version) return;
  rig_.livox_version = rig_.livox_control->version();
  const hw::LivoxStreamConfig& s = rig_.livox_control->stream();
  rig_.point_udp->SetRemote(s.point_host, s.point_port);
  rig_.imu_udp->SetRemote(s.imu_host, s.imu_port);
}

double EmulatorRunner::time() const { return rig_.sim->get_context().get_time(); }

bool EmulatorRunner::WaitForArming() {
  // Before the clock starts: locking the memory (the scene's) takes a while.
  if (e_.realtime && !e_.lockstep) {
    grant_ = TryRealtimeScheduling(e_.realtime_priority, e_.realtime_priority_level, e_.realtime_priority);
  }
  const double t0 = Now();
  double next_heartbeat = t0;
  for (;;) {
    if (g_signal != 0) return Stop("signal");
    if (e_.arm_timeout_s > 0.0 && Now() - t0 > e_.arm_timeout_s) return Stop("arm_timeout");
    rig_.link->Poll(0.0);
    const auto& r = rig_.link->actuator_target();
    if (r.count != seen_) {
      seen_ = r.count;
      if (rig_.source->IsValid(r.message)) break;
      ++prearm_rejected_;
    }
    PollLivox();
    if (rig_.udp->has_remote() && Now() >= next_heartbeat) {
      if (rig_.link->Send(rig_.telemetry->MakeHeartbeat(Eigen::VectorXd::Zero(5)))) ++prearm_heartbeats_;
      next_heartbeat += 1.0;
    }
    SleepUntil(Now() + 5e-4);
  }
  armed_ = true;
  wall0_ = last_command_wall_ = Now();
  Sample();
  return true;
}

void EmulatorRunner::RunClocked() {
  constexpr double kMaxIncrementSteps = 10;  // when behind: catch up in short advances
  pacer_.Start(wall0_);
  for (;;) {
    if (Done()) return;
    PollLivox();
    const double t = time();
    // The wall clock since arming, on the step_s grid; caught up: sleep to its next point.
    const double due = pacer_.Due(Now());
    if (e_.realtime && t >= due - 1e-12) {
      SleepUntil(wall0_ + due + e_.step_s);
      continue;
    }
    double target = e_.realtime ? std::min(due, t + kMaxIncrementSteps * e_.step_s) : t + e_.step_s;
    if (e_.duration_s > 0.0) target = std::min(target, e_.duration_s);
    rig_.gate->open = !Silent(e_.realtime ? Now() - wall0_ : t);
    Advance(target);
    if (e_.realtime && pacer_.Record(Now(), time())) {
      std::fprintf(stderr,
                   "spinner-fcu-emulator: WARNING: %.1f ms behind real time at t = %.3f s (bound %.1f ms; "
                   "event %llu): the flyer may see the link as lost\n",
                   pacer_.last_lag_ms(), time(), e_.lag_bound_ms,
                   static_cast<unsigned long long>(pacer_.over_bound_events()));
    }
    NoteCommands();
  }
}

void EmulatorRunner::RunLockstep() {
  const double period = 1.0 / e_.lockstep_rate_hz;
  for (long long k = 0;; ++k) {
    const double target = e_.step_s + static_cast<double>(k + 1) * period;
    rig_.gate->open = !Silent(time());
    Advance(e_.duration_s > 0.0 ? std::min(target, e_.duration_s) : target);
    ++steps_;
    // The next command: one datagram at a time, so that each step takes exactly one.
    for (;;) {
      if (Done()) return;
      PollLivox();
      const std::uint64_t before = rig_.link->actuator_target().count;
      const int frames = rig_.link->Poll(time());
      if (rig_.link->actuator_target().count != before) break;
      if (frames == 0) SleepUntil(Now() + 1e-4);
    }
    NoteCommands();
  }
}

bool EmulatorRunner::Stop(const char* reason) {
  reason_ = reason;
  return false;
}

bool EmulatorRunner::Silent(double t_since_arm) {
  const bool silent =
      e_.silence_s > 0.0 && t_since_arm >= e_.silence_at_s && t_since_arm < e_.silence_at_s + e_.silence_s;
  silenced_ = silenced_ || silent;
  return silent;
}

bool EmulatorRunner::Done() {
  if (g_signal != 0) return !Stop("signal");
  if (e_.duration_s > 0.0 && time() >= e_.duration_s - 1e-9) return !Stop("duration");
  if (e_.stop_after_silence_s > 0.0 && Now() - last_command_wall_ > e_.stop_after_silence_s) {
    return !Stop("command_silence");
  }
  return false;
}

void EmulatorRunner::NoteCommands() {
  const auto& r = rig_.link->actuator_target();
  if (r.count == seen_) return;
  seen_ = r.count;
  last_command_wall_ = Now();
  last_command_t_ = time();
}

void EmulatorRunner::Advance(double target) {
  const double dt = 1.0 / e_.csv_rate_hz;
  while (static_cast<double>(next_sample_) * dt <= target + 1e-12) {
    const double ts = static_cast<double>(next_sample_) * dt;
    if (ts > time()) rig_.sim->AdvanceTo(ts);
    Sample();
  }
  if (target > time()) rig_.sim->AdvanceTo(target);
}

void EmulatorRunner::Sample() {
  const physics::SpinnerState s = rig_.vehicle.plant->GetSpinnerState(*rig_.plant_context);
  TruthSample x;
  x.t = time();
  x.p_W = s.p_W;
  x.q_WB = s.q_WB;
  x.w_B = s.w_B;
  x.v_W = s.v_W;
  x.rotor_rpm = s.rotor_rpm;
  x.rpm_cmd = rig_.source->get_rpm_cmd_output_port().Eval(*rig_.source_context).head<3>();
  const Eigen::VectorXd& status = rig_.source->get_status_output_port().Eval(*rig_.source_context);
  x.failsafe = status[hw::FcuActuatorSource::kFailsafe] != 0.0;
  log_.Add(x);
  if (on_sample_) on_sample_(x);
  next_sample_ = static_cast<long long>(std::floor(x.t * e_.csv_rate_hz + 1e-6)) + 1;
}

void EmulatorRunner::Finish(study::Results* results, const std::filesystem::path& out) {
  if (armed_ && (log_.samples().empty() || log_.samples().back().t < time())) Sample();
  // Every lockstep step is a command's; in real time the wait for the silence is not flown.
  const double t_end = reason_ == "command_silence" && !e_.lockstep ? std::min(time(), last_command_t_) : time();
  const HoverMetrics m = log_.Evaluate(e_.start, 0.0, t_end);
  study::Results& r = *results;
  const double wall = armed_ ? Now() - wall0_ : 0.0;
  r.Set("end_reason", reason_);
  r.Set("mode", e_.lockstep ? "lockstep" : (e_.realtime ? "realtime" : "free_running"));
  r.Set("armed", armed_);
  r.Set("simulated_s", time());
  r.Set("wall_s", wall);
  r.Set("start_position_m", Vec(e_.start));
  r.Set("trim.yaw_rate_rad_s", rig_.spin_rad_s);
  r.Set("trim.rpm", Vec(rig_.trim_rpm));
  r.Set("hover.interval_s", std::vector<double>{m.interval_s[0], m.interval_s[1]});
  r.Set("hover.samples", m.samples);
  r.Set("hover.rms_error_m", m.rms_error_m);
  r.Set("hover.max_error_m", m.max_error_m);
  r.Set("hover.last_10s.window_s", m.window_s);
  r.Set("hover.last_10s.rms_error_m", m.window_rms_error_m);
  r.Set("hover.last_10s.max_error_m", m.window_max_error_m);
  r.Set("mean_yaw_rate_rad_s", m.mean_yaw_rate_rad_s);
  r.Set("min_altitude_m", m.min_altitude_m);
  r.Set("max_tilt_deg", m.max_tilt_deg);
  r.Set("crashed", m.crashed);
  r.Set("final_position_m", Vec(m.final_position_m));

  const Eigen::VectorXd& status = rig_.source->get_status_output_port().Eval(*rig_.source_context);
  using S = hw::FcuActuatorSource;
  r.Set("commands.accepted", static_cast<long long>(status[S::kAccepted]));
  r.Set("commands.rejected", static_cast<long long>(status[S::kRejected]) + prearm_rejected_);
  r.Set("failsafe.events", static_cast<long long>(status[S::kFailsafeEvents]));
  r.Set("failsafe.active_at_end", status[S::kFailsafe] != 0.0);
  r.Set("failsafe.timeout_s", e_.failsafe_timeout_s);

  const hw::MavlinkLink& link = *rig_.link;
  r.Set("messages.received.set_actuator_control_target", link.actuator_target().count);
  r.Set("messages.received.heartbeat", link.heartbeat().count);
  r.Set("messages.received.frames", link.frames());
  r.Set("messages.received.dropped", link.dropped());
  r.Set("messages.received.lost", link.lost());
  const hw::FcuTelemetryStats& ts = rig_.telemetry->stats();
  r.Set("messages.sent.highres_imu", ts.highres_imu);
  r.Set("messages.sent.esc_status", ts.esc_status);
  r.Set("messages.sent.heartbeat", ts.heartbeat);
  r.Set("messages.sent.heartbeat_before_arming", prearm_heartbeats_);
  r.Set("messages.not_sent.highres_imu", ts.highres_imu_failed);
  r.Set("messages.not_sent.esc_status", ts.esc_status_failed);
  r.Set("messages.not_sent.heartbeat", ts.heartbeat_failed);
  r.Set("messages.muted.mavlink", rig_.mav_gate->muted());
  if (rig_.livox != nullptr) {
    const hw::LivoxSensorStats& ls = rig_.livox->stats();
    r.Set("messages.sent.livox_point_packets", ls.point_packets);
    r.Set("messages.sent.livox_imu_packets", ls.imu_packets);
    r.Set("messages.not_sent.livox_point_packets", ls.point_failed + ls.queue_overflow);
    r.Set("messages.not_sent.livox_imu_packets", ls.imu_failed);
    r.Set("messages.muted.livox", rig_.point_gate->muted() + rig_.imu_gate->muted());
    r.Set("livox.frames", ls.frames);
    r.Set("livox.returns", rig_.livox->writer_stats().returns);
    r.Set("livox.max_queued_packets", static_cast<std::uint64_t>(ls.max_queued));
    r.Set("livox.frames_idle", ls.frames_idle);
    r.Set("livox.imu_idle", ls.imu_idle);
    r.Set("livox.send_lag_ms.min", ls.send_lag_min_ms);
    r.Set("livox.send_lag_ms.max", ls.send_lag_max_ms);
    r.Set("livox.send_lag_ms.mean", ls.send_lag_count > 0 ? ls.send_lag_sum_ms / static_cast<double>(ls.send_lag_count) : 0.0);
    r.Set("livox.timestamp_regressions", ls.timestamp_regressions);
    r.Set("livox.control.enabled", rig_.livox_control != nullptr);
    if (rig_.livox_control != nullptr) {
      const hw::LivoxSensorControl& c = *rig_.livox_control;
      const hw::LivoxStreamConfig& s = c.stream();
      r.Set("livox.control.discoveries", c.stats().discoveries);
      r.Set("livox.control.configurations", c.stats().configurations);
      r.Set("livox.control.refused", c.stats().refused);
      r.Set("livox.control.bad_frames", c.stats().bad_frames);
      r.Set("livox.control.work_mode", s.sampling() ? "sampling" : "idle");
      r.Set("livox.control.point_host", s.point_host + ":" + std::to_string(s.point_port));
      r.Set("livox.control.imu_host", s.imu_host + ":" + std::to_string(s.imu_port));
    }
  }
  r.Set("silence.at_s", e_.silence_at_s);
  r.Set("silence.duration_s", e_.silence_s);
  r.Set("silence.applied", silenced_);
  if (e_.lockstep) r.Set("lockstep.steps", steps_);
  const LagHistogram& lag = pacer_.lag();
  r.Set("realtime.lag_ms.max", lag.max_ms());
  r.Set("realtime.lag_ms.p99", lag.Percentile(0.99));
  r.Set("realtime.lag_ms.mean", lag.mean_ms());
  r.Set("realtime.lag_ms.samples", lag.count());
  r.Set("realtime.lag_ms.last", pacer_.last_lag_ms());
  r.Set("realtime.lag_bound_ms", e_.lag_bound_ms);
  r.Set("realtime.over_bound.events", pacer_.over_bound_events());
  r.Set("realtime.over_bound.samples", pacer_.over_bound_samples());
  r.Set("realtime.over_bound.max_ms", pacer_.over_bound_max_ms());
  r.Set("realtime.sched_fifo", grant_.sched_fifo);
  r.Set("realtime.memory_locked", grant_.memory_locked);
  r.Set("realtime.environment", grant_.description.empty() ? std::string("not real time") : grant_.description);
  if (pacer_.over_bound_events() > 0) {
    std::fprintf(stderr,
                 "spinner-fcu-emulator: WARNING: fell behind real time by more than %.1f ms %llu times (max %.1f "
                 "ms; %s)\n",
                 e_.lag_bound_ms, static_cast<unsigned long long>(pacer_.over_bound_events()),
                 pacer_.over_bound_max_ms(), grant_.description.c_str());
  }
  r.Set("realtime.speed", wall > 0.0 ? time() / wall : 0.0);
  log_.WriteCsv(out / "fcu_emulator.csv", e_.start);
}

// --- The rig: the simulated vehicle and the wire blocks ------------------------------------

namespace hw = systems::hardware;

namespace {

std::unique_ptr<hw::GatedTransport> Gated(const hw::UdpTransportParams& p,
                                          const std::shared_ptr<hw::TransportGate>& g) {
  return std::make_unique<hw::GatedTransport>(std::make_unique<hw::UdpTransport>(p), g);
}

}  // namespace

std::unique_ptr<EmulatorRig> BuildEmulatorRig(const EmulatorRigParams& e, const physics::SpinnerParams& vehicle,
                                              const physics::WindFieldParams& wind, const physics::Scene* scene,
                                              std::uint64_t seed) {
  auto rig = std::make_unique<EmulatorRig>();
  systems::DiagramBuilder builder;
  diagrams::SimulatedVehicleParams vp;
  vp.vehicle = vehicle;
  vp.wind = wind;
  vp.seed = seed;
  vp.scene = scene;
  vp.lidar.num_threads = e.lidar_threads;
  // The Mid-360's frames stay 10 Hz on the wire; cast in chunks, the Lidar's own frames are
  // its pose intervals.
  const double sensor_frame_rate_hz = vp.lidar.frame_rate_hz;
  const bool chunked = e.lidar_chunk_rate_hz > 0.0;
  if (chunked) vp.lidar.frame_rate_hz = vp.lidar.pose_sample_rate_hz = e.lidar_chunk_rate_hz;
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
    rig->point_udp = &static_cast<hw::UdpTransport&>(points->inner());
    rig->imu_udp = &static_cast<hw::UdpTransport&>(imu->inner());
    std::shared_ptr<const hw::TransportGate> sampling;
    if (e.livox_control) {
      hw::LivoxStreamConfig initial;
      initial.point_host = initial.imu_host = e.livox_address;
      initial.point_port = e.point_port;
      initial.imu_port = e.imu_port;
      initial.work_mode = hw::kLivoxWorkModeIdle;
      rig->livox_control = std::make_unique<hw::LivoxSensorControl>(e.livox_sensor, initial);
      rig->livox_version = rig->livox_control->version();
      sampling = rig->livox_control->sampling_gate();
    }
    hw::LivoxSensorSinkParams lsp;
    lsp.writer.points_per_second = vp.lidar.points_per_second;
    lsp.frame_rate_hz = vp.lidar.frame_rate_hz;
    lsp.release_delay_s = chunked ? 0.0 : 1.0 / sensor_frame_rate_hz;
    lsp.writer.frames_per_sensor_frame =
        chunked ? static_cast<int>(std::llround(vp.lidar.frame_rate_hz / sensor_frame_rate_hz)) : 1;
    lsp.imu_rate_hz = vp.lidar_imu.rate_hz;
    lsp.pace = e.pace;
    rig->livox =
        builder.AddNamedSystem<hw::LivoxSensorSink>("livox", std::move(points), std::move(imu), lsp, sampling);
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

}  // namespace spinner::examples
