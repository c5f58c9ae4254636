// Runs spinner-fcu-emulator as a child process and flies it as a scripted flyer would, on
// 127.0.0.1 with the project's own UdpTransport, MavlinkLink and Livox decoding: the hover-trim
// command at 200 Hz and what comes back (HIGHRES_IMU, ESC_STATUS, HEARTBEAT, Livox point frames
// and IMU packets), the silence window, a zero command, lockstep determinism, bad keys. The
// flyer finds and configures the emulated Mid-360 through the Livox SDK2 control plane
// (livox_control.h) as spinner-fly does; a sensor nobody set sampling sends nothing.
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "spinner/physics/spinner_params.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/hardware/livox_control.h"
#include "spinner/systems/hardware/livox_packets.h"
#include "spinner/systems/hardware/livox_sources.h"
#include "spinner/systems/hardware/mavlink_link.h"
#include "spinner/systems/hardware/udp_transport.h"
#include "tests/test_utilities/child_process.h"
#include "tests/test_utilities/run_study.h"

extern char** environ;

namespace spinner {
namespace {

namespace hw = systems::hardware;
using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// The emulator as a child: started with a pipe on its stdout, stopped only by its pid.
class Child : public ::spinner::testing::ChildProcess {
 public:
  Child(const std::vector<std::string>& args, const std::filesystem::path& log)
      : ChildProcess("spinner-fcu-emulator", args, log) {}
};

struct ImuRx {
  double wall_s;
  hw::HighresImu m;
};
struct PointRx {
  double wall_s;                   ///< arrival, the flyer's clock
  std::uint64_t first_ns, last_ns;  ///< the packet's first and last point, the sensor's clock
};
struct LivoxImuRx {
  hw::LivoxHeader h;
  hw::LivoxImuSample s;
};
struct FrameRx {
  std::int64_t index, num_emitted;
  int returns;
  double start_s;
};

// The calling thread at SCHED_FIFO `priority` while in scope, when permitted (as root, as CI
// runs): the scripted flyer plays the flight computer, whose loop spinner-fly runs at FIFO 80.
// At SCHED_OTHER on a busy machine (load 11-14: builds, other HIL runs) it was descheduled long
// enough to miss commands the emulator's failsafe expects and frames its checks count.
class FifoScope {
 public:
  explicit FifoScope(int priority) {
    if (pthread_getschedparam(pthread_self(), &saved_policy_, &saved_) != 0) return;
    sched_param p{};
    p.sched_priority = priority;
    active_ = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) == 0;
  }
  ~FifoScope() {
    if (active_) pthread_setschedparam(pthread_self(), saved_policy_, &saved_);
  }
  FifoScope(const FifoScope&) = delete;
  FifoScope& operator=(const FifoScope&) = delete;

 private:
  int saved_policy_ = SCHED_OTHER;
  sched_param saved_{};
  bool active_ = false;
};

// The scripted flyer: our MAVLink socket, and the two Livox ports the emulator sends to.
class Flyer {
 public:
  Flyer() {
    hw::UdpTransportParams p;
    // As spinner-fly's (livox.receive_buffer_bytes): a test process descheduled for tens of
    // milliseconds on a busy machine lost 76 point datagrams with the default buffer.
    p.receive_buffer_bytes = 4 << 20;
    points_ = std::make_unique<hw::UdpTransport>(p);
    p.receive_buffer_bytes = 0;
    imu_ = std::make_unique<hw::UdpTransport>(p);
  }
  std::vector<std::string> LivoxArgs() const {
    return {"--set", "livox.point_port=" + std::to_string(points_->local_port()), "--set",
            "livox.imu_port=" + std::to_string(imu_->local_port())};
  }
  /// The SDK2 control plane against the emulator's discovery port: our data ports, sampling.
  hw::LivoxControlResult ConfigureLivox(int discovery_port) {
    hw::LivoxControlClientParams c;
    c.discovery_address = c.bind_address = c.host_address = "127.0.0.1";
    c.discovery_port = discovery_port;
    c.discovery_bind_port = c.command_bind_port = 0;
    c.point_port = points_->local_port();
    c.imu_port = imu_->local_port();
    hw::LivoxControlClient client(c);
    return client.Run();
  }
  void Connect(int mavlink_port) {
    hw::UdpTransportParams p;
    p.remote_address = "127.0.0.1";
    p.remote_port = mavlink_port;
    hw::MavlinkLinkParams lp;
    lp.max_datagrams_per_poll = 1;  // one frame a call: every message is seen
    link_ = std::make_unique<hw::MavlinkLink>(std::make_unique<hw::UdpTransport>(p), lp);
  }
  void Command(const Eigen::Vector3d& controls) {
    hw::SetActuatorControlTarget m;
    for (int i = 0; i < 3; ++i) m.controls[static_cast<std::size_t>(i)] = static_cast<float>(controls[i]);
    m.target_system = 1;
    m.target_component = 1;
    link_->Send(m);
  }
  void Pump() {
    const double now = Seconds(t0_);
    for (int i = 0; i < 1000 && link_->Poll(now) > 0; ++i) {
      if (link_->imu().count != imu_count_) imus.push_back({now, link_->imu().message});
      if (link_->esc_status().count != esc_count_) escs.push_back(link_->esc_status().message);
      imu_count_ = link_->imu().count;
      esc_count_ = link_->esc_status().count;
    }
    heartbeats = link_->heartbeat().count;
    std::uint8_t buffer[2048];
    for (int i = 0; i < 1000; ++i) {
      const std::size_t n = points_->Receive(buffer, sizeof(buffer));
      if (n == 0) break;
      if (n >= hw::kLivoxHeaderSize) {
        const hw::LivoxHeader h = hw::ReadLivoxHeader(buffer);
        const std::uint64_t span = h.dot_num > 0 ? (h.dot_num - 1u) * h.time_interval * 100u / h.dot_num : 0u;
        point_rx.push_back({now, h.timestamp_ns, h.timestamp_ns + span});
      }
      if (assembler_.Feed(buffer, n, now) != hw::LivoxDecodeError::kNone) ++bad_point_packets;
      const auto& f = assembler_.latest_frame();
      if (f && (frames.empty() || frames.back().index != f->frame_index)) {
        frames.push_back({f->frame_index, f->num_emitted, f->size(), f->frame_start_time_s});
      }
    }
    for (int i = 0; i < 1000; ++i) {
      const std::size_t n = imu_->Receive(buffer, sizeof(buffer));
      if (n == 0) break;
      LivoxImuRx rx;
      if (hw::DecodeLivoxImuPacket(buffer, n, true, &rx.h, &rx.s) == hw::LivoxDecodeError::kNone) {
        livox_imus.push_back(rx);
      } else {
        ++bad_imu_packets;
      }
    }
  }
  /// Sends `controls(k)` at rate_hz for duration_s, pumping in between.
  template <typename F>
  void Fly(double duration_s, double rate_hz, F controls) {
    const auto start = Clock::now();
    long long k = 0;
    while (Seconds(start) < duration_s) {
      if (Seconds(start) >= k / rate_hz) Command(controls(k++));
      Pump();
      std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  }
  const hw::LivoxPointStats& point_stats() const { return assembler_.stats(); }

  std::vector<ImuRx> imus;
  std::vector<hw::EscStatus> escs;
  std::vector<LivoxImuRx> livox_imus;
  std::vector<PointRx> point_rx;
  std::vector<FrameRx> frames;
  std::uint64_t heartbeats = 0, bad_point_packets = 0, bad_imu_packets = 0;

 private:
  FifoScope fifo_{80};
  Clock::time_point t0_ = Clock::now();
  std::unique_ptr<hw::UdpTransport> points_, imu_;
  std::unique_ptr<hw::MavlinkLink> link_;
  hw::LivoxFrameAssembler assembler_;
  std::uint64_t imu_count_ = 0, esc_count_ = 0;
};

struct Trim {
  double spin, max_rpm;
  Eigen::Vector3d rpm;
  Eigen::Vector3d controls() const { return rpm / max_rpm; }
};

Trim HoverTrim() {
  const physics::SpinnerParams p = physics::DefaultSpinnerParams();
  const physics::SpinnerPlant plant(p);
  Trim t;
  t.spin = plant.CalcSteadyYawRate();
  t.rpm = plant.CalcHoverTrimRpm(t.spin);
  t.max_rpm = p.max_rpm;
  return t;
}

std::filesystem::path OutDir(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() /
                   ("spinner-fcu-emulator-test-" + std::to_string(getpid()) + "-" + name);
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

// Starts the emulator with `args` (and the flyer's Livox ports), reads the ready line, runs the
// Livox control plane (unless configure_livox is false, or the emulator has none) and connects
// the flyer to the MAVLink port the line names. The emulator's control-plane ports are
// ephemeral, so that nothing else on the machine can take them.
std::unique_ptr<Child> Start(Flyer* flyer, const std::filesystem::path& out, std::vector<std::string> args,
                             bool configure_livox = true) {
  std::vector<std::string> all = {"--quiet", "--out", out.string(), "--set", "arm_timeout_s=20",
                                  "--set", "stop_after_silence_s=0.5", "--set", "mavlink.bind_port=0",
                                  "--set", "livox.discovery_port=0", "--set", "livox.command_port=0"};
  all.insert(all.end(), args.begin(), args.end());
  const auto livox = flyer->LivoxArgs();
  all.insert(all.end(), livox.begin(), livox.end());
  auto child = std::make_unique<Child>(all, out / "stderr.log");
  const std::string line = child->ReadLine(30.0);
  const auto ready = nlohmann::json::parse(line.empty() ? "{}" : line);
  EXPECT_TRUE(ready.value("ready", false)) << "ready line: '" << line << "'";
  EXPECT_EQ(ready.value("pid", 0), child->pid());
  if (configure_livox && ready.contains("livox_discovery_port")) {
    const hw::LivoxControlResult lr = flyer->ConfigureLivox(ready.value("livox_discovery_port", 0));
    EXPECT_EQ(lr.device.command_port, ready.value("livox_command_port", -1));
    EXPECT_EQ(lr.device.device_type, hw::kLivoxDeviceTypeMid360);
  }
  flyer->Connect(ready.value("mavlink_port", 0));
  return child;
}

nlohmann::json Finish(Flyer* flyer, Child* child, const std::filesystem::path& out) {
  const auto t0 = Clock::now();
  while (!child->Wait(0.0) && Seconds(t0) < 10.0) {
    flyer->Pump();
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  EXPECT_TRUE(child->Wait(0.0)) << "the emulator did not stop after the commands did";
  EXPECT_EQ(child->exit_status(), 0) << testing::ReadFile(out / "stderr.log");
  std::ifstream in(out / "results.json");
  return in ? nlohmann::json::parse(in) : nlohmann::json::object();
}

TEST(FcuEmulatorTest, HoverTrimOverTheWire) {
  const Trim trim = HoverTrim();
  const auto out = OutDir("hover");
  Flyer flyer;
  auto child = Start(&flyer, out, {});
  flyer.Fly(2.0, 200.0, [&](long long) { return trim.controls(); });
  // What arrived while commanded (after it, the failsafe stops the motors).
  const std::size_t imus = flyer.imus.size(), escs = flyer.escs.size(), livox_imus = flyer.livox_imus.size();
  const nlohmann::json r = Finish(&flyer, child.get(), out);
  flyer.imus.resize(imus);
  flyer.escs.resize(escs);
  flyer.livox_imus.resize(livox_imus);

  // HIGHRES_IMU: every 5 ms of simulated time from 0, at rest in the spinning hover (FRD).
  // The counts and the rate are wall-clock figures: measured 399-400 samples at 200.01-200.05 Hz
  // on a loaded 2-core machine (real-time lag up to 103 ms), 162-172 Hz when the lag reached
  // 200-290 ms on an overloaded one; they keep their bounds.
  ASSERT_GT(flyer.imus.size(), 300u);
  const double span = flyer.imus.back().wall_s - flyer.imus.front().wall_s;
  EXPECT_NEAR((flyer.imus.size() - 1) / span, 200.0, 20.0);
  EXPECT_EQ(flyer.imus.front().m.time_usec, 0u);
  Eigen::Vector3d acc = Eigen::Vector3d::Zero(), gyro = Eigen::Vector3d::Zero();
  for (std::size_t i = 0; i < flyer.imus.size(); ++i) {
    const hw::HighresImu& m = flyer.imus[i].m;
    if (i > 0) {
      ASSERT_EQ(m.time_usec - flyer.imus[i - 1].m.time_usec, 5000u) << i;
    }
    EXPECT_EQ(m.fields_updated, 0x3F);
    acc += Eigen::Vector3d(m.xacc, m.yacc, m.zacc);
    gyro += Eigen::Vector3d(m.xgyro, m.ygyro, m.zgyro);
  }
  acc /= flyer.imus.size();
  gyro /= flyer.imus.size();
  // The means are the simulated IMU's (seeded) biases and scale errors: measured acc z -9.7323,
  // |acc xy| 0.090 m/s^2, gyro z 0.0041 rad/s off the spin, |gyro xy| 0.0077 rad/s, the same on
  // every run to 1e-4; tolerances 2x.
  EXPECT_NEAR(acc.z(), -9.81, 0.16);
  EXPECT_NEAR(acc.head<2>().norm(), 0.0, 0.18);
  EXPECT_NEAR(gyro.z(), -trim.spin, 0.01);
  EXPECT_NEAR(gyro.head<2>().norm(), 0.0, 0.016);

  // ESC_STATUS at 500 Hz near the commanded rpm (measured within 14-29 rpm over seven runs;
  // tolerance 2x the largest); HEARTBEAT, armed.
  ASSERT_GT(flyer.escs.size(), 800u);
  for (const hw::EscStatus& m : {flyer.escs[flyer.escs.size() / 2], flyer.escs.back()}) {
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(m.rpm[static_cast<std::size_t>(i)], trim.rpm[i], 60.0) << i;
    EXPECT_EQ(m.rpm[3], 0);
  }
  EXPECT_GE(flyer.heartbeats, 2u);

  // Livox: valid point packets, 20,000-slot frames at 10 Hz, IMU packets at 200 Hz (in g).
  EXPECT_EQ(flyer.bad_point_packets, 0u);
  EXPECT_EQ(flyer.point_stats().lost_packets, 0u);
  ASSERT_GE(flyer.frames.size(), 15u);
  for (std::size_t i = 0; i < flyer.frames.size(); ++i) {
    const FrameRx& f = flyer.frames[i];
    EXPECT_EQ(f.index, static_cast<std::int64_t>(i));
    EXPECT_EQ(f.num_emitted, 20000) << "frame " << f.index;
    // The garage surrounds it: measured at least 19,848 returns (152 dropouts) in every frame of
    // every run; up to twice the dropouts allowed.
    EXPECT_GT(f.returns, 19690) << "frame " << f.index;
    EXPECT_NEAR(f.start_s, 0.1 * f.index, 1e-9);
  }
  EXPECT_EQ(flyer.bad_imu_packets, 0u);
  ASSERT_GT(flyer.livox_imus.size(), 300u);
  for (std::size_t i = 1; i < flyer.livox_imus.size(); ++i) {
    ASSERT_EQ(flyer.livox_imus[i].h.timestamp_ns - flyer.livox_imus[i - 1].h.timestamp_ns, 5000000u) << i;
  }
  // The point packets in time: timestamps never go back, none left before its last point was
  // due (the emulator's clock), and when each arrived after its last point (the flyer's clock
  // aligned to the simulation's by the earliest HIGHRES_IMU: a sample leaves when it is due).
  // The arrival lag is reported, not bounded: it is a wall-clock figure of a busy machine.
  ASSERT_GT(flyer.point_rx.size(), 1000u);
  double offset = std::numeric_limits<double>::infinity();
  for (const ImuRx& i : flyer.imus) offset = std::min(offset, i.wall_s - 1e-6 * static_cast<double>(i.m.time_usec));
  std::vector<double> arrival_ms;
  std::size_t regressions = 0;
  for (std::size_t i = 0; i < flyer.point_rx.size(); ++i) {
    const PointRx& p = flyer.point_rx[i];
    if (i > 0 && p.first_ns < flyer.point_rx[i - 1].first_ns) ++regressions;
    arrival_ms.push_back(1e3 * (p.wall_s - offset - 1e-9 * static_cast<double>(p.last_ns)));
  }
  EXPECT_EQ(regressions, 0u);
  EXPECT_EQ(r.at("livox").value("timestamp_regressions", -1), 0);
  // Cast in 1 ms chunks, a packet leaves when its last point has been cast: within one chunk
  // of that point's time, on the emulator's clock (a simulated-time figure, not a timing one).
  EXPECT_GE(r.at("livox").at("send_lag_ms").value("min", -1.0), 0.0);
  EXPECT_LE(r.at("livox").at("send_lag_ms").value("max", 99.0), 1.0 + 1e-6);
  std::sort(arrival_ms.begin(), arrival_ms.end());
  auto q = [&](double f) { return arrival_ms[static_cast<std::size_t>(f * (arrival_ms.size() - 1))]; };
  std::printf("point packets: %zu; arrival after the last point: min %.2f, p50 %.2f, p90 %.2f, p99 %.2f, max %.2f ms; "
              "sent after it (emulator clock): min %.3f, mean %.3f, max %.3f ms\n",
              arrival_ms.size(), q(0.0), q(0.5), q(0.9), q(0.99), q(1.0),
              r["livox"]["send_lag_ms"]["min"].get<double>(), r["livox"]["send_lag_ms"]["mean"].get<double>(),
              r["livox"]["send_lag_ms"]["max"].get<double>());

  // One sample's |a| (noise, bias, the mount's centripetal term): measured 1.0150-1.0185 g.
  const hw::LivoxImuSample& s = flyer.livox_imus.back().s;
  EXPECT_NEAR(std::hypot(s.accel_g[0], s.accel_g[1], s.accel_g[2]), 1.0, 0.04);

  // The truth: armed, hovering where it started, counted.
  EXPECT_EQ(r.value("end_reason", ""), "command_silence");
  EXPECT_TRUE(r.value("armed", false));
  EXPECT_FALSE(r.value("crashed", true));
  // The trim holds it (the command is constant, so its timing does not matter): measured max
  // error 4.2e-5 m and a mean spin 8.6e-7 rad/s off the trim's, the same on every run; bounds 2x.
  EXPECT_LT(r.at("hover").value("max_error_m", 9.0), 8.5e-5);
  EXPECT_NEAR(r.value("mean_yaw_rate_rad_s", 0.0), trim.spin, 2e-6);
  EXPECT_GT(r.at("commands").value("accepted", 0), 300);
  EXPECT_EQ(r.at("failsafe").value("events", -1), 1);  // when the commands stopped
  EXPECT_GE(r.at("messages").at("sent").value("highres_imu", 0), static_cast<int>(flyer.imus.size()));
  EXPECT_GT(r.at("messages").at("sent").value("livox_point_packets", 0), 3000);
  EXPECT_EQ(r.at("messages").at("not_sent").value("livox_point_packets", -1), 0);
  EXPECT_GT(r.at("realtime").at("lag_ms").value("samples", 0), 1000);
  std::printf("real-time lag: max %.3f ms, p99 %.3f ms, mean %.3f ms; over %.0f ms: %d events (max %.3f ms); %s\n",
              r["realtime"]["lag_ms"]["max"].get<double>(), r["realtime"]["lag_ms"]["p99"].get<double>(),
              r["realtime"]["lag_ms"]["mean"].get<double>(), r["realtime"]["lag_bound_ms"].get<double>(),
              r["realtime"]["over_bound"]["events"].get<int>(), r["realtime"]["over_bound"]["max_ms"].get<double>(),
              r["realtime"]["environment"].get<std::string>().c_str());
  // The lag statistic and its bound are reported, consistent with each other.
  const nlohmann::json& rt = r.at("realtime");
  EXPECT_DOUBLE_EQ(rt.value("lag_bound_ms", 0.0), 25.0);
  EXPECT_LE(rt.at("over_bound").value("max_ms", -1.0), rt.at("lag_ms").value("max", -1.0) + 1e-9);
  EXPECT_EQ(rt.at("over_bound").value("events", -1) == 0, rt.at("over_bound").value("samples", -1) == 0);
  EXPECT_TRUE(rt.at("sched_fifo").is_boolean());
  // The control plane: found once, configured (hosts, then sampling), nothing refused.
  const nlohmann::json& lc = r.at("livox").at("control");
  EXPECT_TRUE(lc.value("enabled", false));
  EXPECT_GE(lc.value("discoveries", 0), 1);
  EXPECT_GE(lc.value("configurations", 0), 2);
  EXPECT_EQ(lc.value("refused", -1), 0);
  EXPECT_EQ(lc.value("work_mode", ""), "sampling");
  EXPECT_EQ(r.at("livox").value("frames_idle", -1), 0);
  EXPECT_TRUE(std::filesystem::exists(out / "fcu_emulator.csv"));
  if (!HasFailure()) std::filesystem::remove_all(out);
}

TEST(FcuEmulatorTest, SilenceLeavesAGapOfItsLength) {
  const Trim trim = HoverTrim();
  const auto out = OutDir("silence");
  Flyer flyer;
  auto child = Start(&flyer, out, {"--set", "silence.at_s=0.6", "--set", "silence.duration_s=0.5"});
  flyer.Fly(1.8, 200.0, [&](long long) { return trim.controls(); });
  const nlohmann::json r = Finish(&flyer, child.get(), out);
  ASSERT_GT(flyer.imus.size(), 100u);
  double wall_gap = 0, sim_gap = 0;
  for (std::size_t i = 1; i < flyer.imus.size(); ++i) {
    if (flyer.imus[i].wall_s - flyer.imus[i - 1].wall_s > wall_gap) {
      wall_gap = flyer.imus[i].wall_s - flyer.imus[i - 1].wall_s;
      sim_gap = 1e-6 * static_cast<double>(flyer.imus[i].m.time_usec - flyer.imus[i - 1].m.time_usec);
    }
  }
  // The silence is a wall-clock window, so all three gaps follow the machine's lag: measured
  // 0.508-0.520 s of wall time and 0.505 s of simulated time on a loaded 2-core machine, but
  // 0.395-0.485 s simulated when the real-time lag reached 200-290 ms on an overloaded one.
  // They keep their tolerances.
  EXPECT_NEAR(wall_gap, 0.5, 0.06);
  EXPECT_NEAR(sim_gap, 0.5, 0.03);  // the simulation went on
  double livox_gap = 0;
  for (std::size_t i = 1; i < flyer.livox_imus.size(); ++i) {
    livox_gap = std::max(livox_gap, 1e-9 * static_cast<double>(flyer.livox_imus[i].h.timestamp_ns -
                                                               flyer.livox_imus[i - 1].h.timestamp_ns));
  }
  EXPECT_NEAR(livox_gap, 0.5, 0.03);
  EXPECT_TRUE(r.at("silence").value("applied", false));
  EXPECT_GT(r.at("messages").at("muted").value("mavlink", 0), 100);
  EXPECT_GT(r.at("messages").at("muted").value("livox", 0), 100);
  if (!HasFailure()) std::filesystem::remove_all(out);
}

// A Mid-360 that no host has set sampling streams nothing, however long it flies.
TEST(FcuEmulatorTest, TheSensorStreamsOnlyOnceAHostSetsItSampling) {
  const Trim trim = HoverTrim();
  const auto out = OutDir("idle");
  Flyer flyer;
  auto child = Start(&flyer, out, {}, /*configure_livox=*/false);
  flyer.Fly(1.0, 200.0, [&](long long) { return trim.controls(); });
  const nlohmann::json r = Finish(&flyer, child.get(), out);
  EXPECT_GT(flyer.imus.size(), 100u);  // the FCU talks
  EXPECT_TRUE(flyer.frames.empty());
  EXPECT_TRUE(flyer.livox_imus.empty());
  EXPECT_EQ(flyer.point_stats().packets, 0u);
  EXPECT_EQ(r.at("messages").at("sent").value("livox_point_packets", -1), 0);
  EXPECT_EQ(r.at("messages").at("sent").value("livox_imu_packets", -1), 0);
  EXPECT_GE(r.at("livox").value("frames_idle", 0), 8);
  EXPECT_GE(r.at("livox").value("imu_idle", 0), 150);
  EXPECT_EQ(r.at("livox").at("control").value("work_mode", ""), "idle");
  EXPECT_EQ(r.at("livox").at("control").value("discoveries", -1), 0);
  if (!HasFailure()) std::filesystem::remove_all(out);
}

// Zero thrust: it falls to its feet (0.09 m under the CoM). SIGTERM ends the run cleanly.
TEST(FcuEmulatorTest, ZeroCommandDescendsAndSigtermEndsCleanly) {
  const auto out = OutDir("zero");
  Flyer flyer;
  auto child = Start(&flyer, out, {"--set", "scene=none"});
  flyer.Fly(1.2, 200.0, [](long long) { return Eigen::Vector3d::Zero().eval(); });
  child->Signal(SIGTERM);
  const nlohmann::json r = Finish(&flyer, child.get(), out);
  EXPECT_EQ(r.value("end_reason", ""), "signal");
  EXPECT_TRUE(r.value("crashed", false));
  // Measured 0.0800 m: the feet 0.09 m under the CoM, less the contact's deflection at impact.
  EXPECT_NEAR(r.value("min_altitude_m", 9.0), 0.09, 0.02);
  EXPECT_EQ(r.at("failsafe").value("events", -1), 0);
  EXPECT_FALSE(r.at("messages").at("sent").contains("livox_point_packets"));
  if (!HasFailure()) std::filesystem::remove_all(out);
}

// A lockstep flyer: command k, then wait for the HIGHRES_IMU of (k + 1) * 5 ms.
nlohmann::json FlyLockstep(const std::string& name, std::string* csv) {
  const Trim trim = HoverTrim();
  const auto out = OutDir(name);
  Flyer flyer;
  auto child = Start(&flyer, out, {"--set", "lockstep=true"});
  for (long long k = 0; k < 200; ++k) {
    Eigen::Vector3d u = trim.controls();
    u[k % 3] *= 1.0 + 0.02 * std::sin(0.1 * static_cast<double>(k));
    flyer.Command(u);
    const auto t0 = Clock::now();
    const std::uint64_t want = static_cast<std::uint64_t>(k + 1) * 5000u;
    while ((flyer.imus.empty() || flyer.imus.back().m.time_usec < want) && Seconds(t0) < 2.0) {
      flyer.Pump();
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
    if (flyer.imus.empty() || flyer.imus.back().m.time_usec != want) {
      ADD_FAILURE() << "step " << k << ": no HIGHRES_IMU at " << want << " us";
      break;
    }
  }
  const nlohmann::json r = Finish(&flyer, child.get(), out);
  *csv = testing::ReadFile(out / "fcu_emulator.csv");
  if (!::testing::Test::HasFailure()) std::filesystem::remove_all(out);
  EXPECT_EQ(r.at("lockstep").value("steps", 0), 200);
  EXPECT_GE(flyer.frames.size(), 8u);
  return r;
}

TEST(FcuEmulatorTest, LockstepIsDeterministic) {
  std::string csv_a, csv_b;
  const nlohmann::json a = FlyLockstep("lockstep-a", &csv_a);
  const nlohmann::json b = FlyLockstep("lockstep-b", &csv_b);
  EXPECT_NEAR(a.value("simulated_s", 0.0), 0.001 + 200 * 0.005, 1e-9);
  for (const char* key : {"hover", "mean_yaw_rate_rad_s", "min_altitude_m", "max_tilt_deg", "crashed",
                          "final_position_m", "commands", "failsafe"}) {
    EXPECT_EQ(a.at(key), b.at(key)) << key;
  }
  // The Livox figures but the control plane's (a retried request is not the simulation's).
  nlohmann::json la = a.at("livox"), lb = b.at("livox");
  la.erase("control");
  lb.erase("control");
  EXPECT_EQ(la, lb);
  EXPECT_EQ(a.at("messages").at("sent"), b.at("messages").at("sent"));
  EXPECT_FALSE(csv_a.empty());
  EXPECT_EQ(csv_a, csv_b);
}

TEST(FcuEmulatorTest, BadKeysExitWithStatusTwoNamingThem) {
  const auto out = OutDir("bad");
  const auto log = out / "log.txt";
  const std::string args = "--out " + (out / "run").string();
  EXPECT_EQ(testing::RunStudyBinary("spinner-fcu-emulator", args + " --set mavlink.bind_prot=1", log), 2);
  EXPECT_NE(testing::ReadFile(log).find("mavlink.bind_prot"), std::string::npos) << testing::ReadFile(log);
  EXPECT_EQ(testing::RunStudyBinary("spinner-fcu-emulator", args + " --set scene=forest", log), 2);
  EXPECT_NE(testing::ReadFile(log).find("'scene'"), std::string::npos) << testing::ReadFile(log);
  if (!HasFailure()) std::filesystem::remove_all(out);
}

}  // namespace
}  // namespace spinner
