// bench_fcu_latency: end-to-end latency of the hardware backend, from an
// IMU frame arriving to the rotor command it caused leaving, over real UDP on 127.0.0.1.
//
// A peer thread plays the flight controller: it sends HIGHRES_IMU at 400 Hz on an absolute
// clock, frame k carrying xgyro = k, and stamps each send (CLOCK_MONOTONIC). The flyer is the
// hardware backend's chain on the RealtimeExecutor:
//
//   (HIGHRES_IMU) ~~> [FcuImuSource] --gyro--> [ZeroOrderHold: INDI's discrete update]
//                     --> [Gain] --rpm_cmd--> [FcuMotorSink] ~~> (SET_ACTUATOR_CONTROL_TARGET)
//
// The gain maps gyro x = k to controls[0] = k / 10^4, so the peer, busy-polling its socket,
// knows which IMU frame each command carries; the latency of frame k is the arrival of the
// first command carrying k minus frame k's send time. The chain's work is what the flight
// stack's is (INDI's arithmetic is microseconds); "with the NMPC, LIO share" adds blocks that
// compute for 4 ms at 100 Hz and 7 ms at 10 Hz (stand-ins for the NMPC's solve and the LIO's
// frame): in the loop thread they delay whatever falls behind them; "in groups" puts them in
// execution groups (worker threads at SCHED_FIFO 60 and 50 below the loop's 80, as
// spinner-fly does), so that the fast chain never waits for them. Also printed: the loop
// thread's lateness (each event time's start against its deadline) and its deadline misses.
//
// Configurations: periodic polling at the studies' rates (poll 400 Hz, INDI 500 Hz, commands
// 400 Hz) and everything at 1 kHz; and spinner-fly's event-driven chain (FdNotifier wakes a
// message event on the datagram: IMU source update, then the command). Each idle and with the other core loaded. Prints p50, p99
// and max in microseconds, and the frames that produced no command (superseded by the next
// frame before a command went out). Goal: p99 <= 1 ms plus the NMPC's share.
//
// With --live, the same loop also feeds a LiveStream (viewer/live_stream.h) as spinner-fly's
// recorder will: a LiveFeed block writes a poses record (104 bytes) every 10 ms and a
// 2000-point frames record (28,040 bytes) every 100 ms from the loop thread; spinner-fly's
// configuration and the polled flight rates run without a stream, with a stream and no client,
// and with a stream and a connected client that reads everything (a raw WebSocket on loopback),
// so that the loop lateness p99 can be compared across the three.
//
//   bench_fcu_latency [seconds per run] [--live]   (default 5)
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <pthread.h>
#include <sched.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/realtime/fd_notifier.h"
#include "spinner/study/statistics.h"
#include "spinner/diagrams/realtime/realtime_executor.h"
#include "spinner/systems/hardware/fcu_blocks.h"
#include "spinner/systems/hardware/mavlink_link.h"
#include "spinner/systems/hardware/udp_transport.h"
#include "spinner/systems/primitives/gain.h"
#include "spinner/systems/primitives/zero_order_hold.h"
#include "spinner/viewer/live_stream.h"

namespace {

namespace sys = spinner::systems;
namespace hw = spinner::systems::hardware;

constexpr double kMaxRpm = 28000.0;
constexpr double kScale = 1e4;  // controls[0] = k / kScale

double Now() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Computes for `busy_s` every `period` (the NMPC's or the LIO's share of the loop): a discrete
// update, so that it can run in an execution group.
class Busy final : public sys::LeafSystem {
 public:
  Busy(double period, double offset, double busy_s) {
    DeclareDiscreteState(1);
    DeclarePeriodicDiscreteUpdateEvent(period, offset, [busy_s](const sys::Context&, sys::DiscreteValues* next) {
      const double t0 = Now();
      volatile double x = 0;
      while (Now() - t0 < busy_s) x = x + 1.0;
      next->get_mutable_vector(0)[0] += 1.0;
    });
  }
};

// Writes replay records into a live stream from the loop thread, as the flight recorder does:
// a poses record at 100 Hz, a 2000-point frames record at 10 Hz (contents are a pattern; only
// their sizes and rates matter here).
class LiveFeed final : public sys::LeafSystem {
 public:
  explicit LiveFeed(spinner::viewer::LiveStream* stream) {
    auto pose = std::make_shared<std::vector<std::uint8_t>>(104, 0);
    auto frame = std::make_shared<std::vector<std::uint8_t>>(28040, 0);
    for (std::size_t i = 8; i < frame->size(); ++i) (*frame)[i] = static_cast<std::uint8_t>(i);
    DeclarePeriodicPublishEvent(0.01, 0.0013, [stream, pose](const sys::Context& ctx) {
      const double t = ctx.get_time();
      std::memcpy(pose->data(), &t, 8);
      stream->Write(spinner::viewer::Layer::kPoses, pose->data(), pose->size());
    });
    DeclarePeriodicPublishEvent(0.1, 0.0057, [stream, frame](const sys::Context& ctx) {
      const double t = ctx.get_time();
      std::memcpy(frame->data(), &t, 8);
      stream->Write(spinner::viewer::Layer::kFrames, frame->data(), frame->size());
    });
  }
};

// A viewer that reads everything: upgrades, then reads and discards until stopped.
class LiveReader {
 public:
  explicit LiveReader(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    const std::string request =
        "GET /live HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    if (fd_ < 0 || ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0 ||
        ::send(fd_, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size())) {
      std::fprintf(stderr, "bench_fcu_latency: cannot connect a live client to 127.0.0.1:%d\n", port);
      std::exit(1);
    }
    thread_ = std::thread([this] {
      std::vector<std::uint8_t> buffer(1 << 16);
      while (!stop_.load(std::memory_order_relaxed)) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        const ssize_t n = ::recv(fd_, buffer.data(), buffer.size(), 0);
        if (n <= 0) break;
        bytes_.fetch_add(static_cast<std::size_t>(n), std::memory_order_relaxed);
      }
    });
  }
  ~LiveReader() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }
  std::size_t bytes() const { return bytes_.load(); }

 private:
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::atomic<std::size_t> bytes_{0};
  std::thread thread_;
};

enum class Live { kOff, kNoClient, kClient };

struct Config {
  const char* name;
  double poll_hz, indi_hz, command_hz;
  bool nmpc_share;
  bool event_driven = false;  ///< spinner-fly's default: the datagram wakes the chain
  /// The NMPC's and the LIO's stand-ins in execution groups of their own (worker threads, as
  /// spinner-fly runs them); false: in the loop thread, as the first wave did.
  bool groups = false;
};

void RunOne(const Config& c, double seconds, bool loaded, Live live = Live::kOff) {
  std::unique_ptr<spinner::viewer::LiveStream> stream;
  std::unique_ptr<LiveReader> reader;
  if (live != Live::kOff) {
    stream = std::make_unique<spinner::viewer::LiveStream>(
        R"({"format": "spinner-replay", "version": 1, "study": "bench_fcu_latency", "live": true, "layers": {}})");
    if (live == Live::kClient) {
      reader = std::make_unique<LiveReader>(stream->port());
      for (int i = 0; i < 5000 && stream->counters().clients_connected != 1; ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
  }
  hw::UdpTransportParams fp;  // the flyer's socket
  auto flyer_link = std::make_shared<hw::MavlinkLink>(std::make_unique<hw::UdpTransport>(fp));
  const int flyer_port = static_cast<hw::UdpTransport&>(flyer_link->transport()).local_port();
  hw::UdpTransportParams pp;  // the peer's (the FCU's)
  pp.remote_address = "127.0.0.1";
  pp.remote_port = flyer_port;
  hw::MavlinkLinkParams fcu_ids;
  fcu_ids.component_id = 1;
  hw::MavlinkLink peer(std::make_unique<hw::UdpTransport>(pp), fcu_ids);
  static_cast<hw::UdpTransport&>(flyer_link->transport())
      .SetRemote("127.0.0.1", static_cast<hw::UdpTransport&>(peer.transport()).local_port());

  sys::DiagramBuilder builder;
  hw::FcuImuSourceParams ip;
  ip.rate_hz = c.poll_hz;
  ip.periodic = !c.event_driven;
  auto* imu = builder.AddSystem<hw::FcuImuSource>(flyer_link, ip);
  auto* gain = builder.AddSystem<sys::Gain>(kMaxRpm / kScale, 3);
  if (c.event_driven) {  // INDI's update runs in the chain (its arithmetic: microseconds)
    builder.Connect(imu->get_gyro_output_port(), gain->get_input_port(0));
  } else {
    auto* indi = builder.AddSystem<sys::ZeroOrderHold>(1.0 / c.indi_hz, 3);
    builder.Connect(imu->get_gyro_output_port(), indi->get_input_port(0));
    builder.Connect(indi->get_output_port(0), gain->get_input_port(0));
  }
  hw::FcuMotorSinkParams mp;
  mp.max_rpm = kMaxRpm;
  mp.rate_hz = c.command_hz;
  auto* motors = builder.AddSystem<hw::FcuMotorSink>(flyer_link, mp);
  builder.Connect(gain->get_output_port(0), motors->get_rpm_cmd_input_port());
  if (c.nmpc_share) {
    auto* nmpc = builder.AddNamedSystem<Busy>("nmpc", 0.01, 0.0033, 0.004);  // 4 ms at 100 Hz
    auto* lio = builder.AddNamedSystem<Busy>("lio", 0.1, 0.0071, 0.007);     // 7 ms at 10 Hz
    if (c.groups) {
      sys::ExecutionGroup g;
      g.name = "nmpc";
      g.priority = 60;
      builder.SetExecutionGroup(*nmpc, g);
      g.name = "lio";
      g.priority = 50;
      builder.SetExecutionGroup(*lio, g);
    }
  }
  if (stream) builder.AddNamedSystem<LiveFeed>("live_feed", stream.get());
  auto diagram = builder.Build();
  sys::RealtimeExecutorOptions eo;
  eo.duration = seconds;
  sys::RealtimeExecutor ex(*diagram, eo);
  std::unique_ptr<sys::FdNotifier> notifier;
  if (c.event_driven) {  // as spinner-fly does it
    sys::Context* imu_context = &diagram->GetMutableSubsystemContext(*imu, &ex.get_mutable_context());
    const sys::Context* motor_context = &diagram->GetSubsystemContext(*motors, ex.get_context());
    const int id = ex.AddMessageHandler([&, imu_context, motor_context](sys::Context&) {
      sys::RunDiscreteUpdateNow(imu_context, [&](const sys::Context& ctx, sys::DiscreteValues* next) {
        imu->Update(ctx, next);
      });
      motors->SendCommand(*motor_context);
      notifier->Acknowledge();
    });
    notifier = std::make_unique<sys::FdNotifier>(
        static_cast<const hw::UdpTransport&>(flyer_link->transport()).fd(), &ex, id);
  }

  const int frames = static_cast<int>(seconds * 400.0) - 40;
  std::vector<double> sent(static_cast<size_t>(frames) + 1, NAN), latency;
  latency.reserve(sent.size());
  std::atomic<bool> stop{false};
  std::thread load;
  if (loaded) {
    load = std::thread([&] {
      volatile double x = 0;
      while (!stop.load(std::memory_order_relaxed)) x = x + 1.0;
    });
  }
  std::thread fcu([&] {
    // The peer stands in for the flight controller, a processor of its own: it runs at the top
    // SCHED_FIFO priority (when permitted), so that the flyer's threads never delay it.
    sched_param sp{};
    sp.sched_priority = sched_get_priority_max(SCHED_FIFO);
    pthread_setschedparam(pthread_self(), SCHED_FIFO, &sp);
    const double t0 = Now() + 0.1;
    std::vector<char> seen(sent.size(), 0);
    int next = 1;
    while (!stop.load()) {
      const double now = Now();
      if (next <= frames && now >= t0 + next / 400.0) {
        hw::HighresImu m;
        m.xgyro = static_cast<float>(next);
        m.zacc = -9.81f;
        m.time_usec = static_cast<std::uint64_t>(now * 1e6);
        m.fields_updated = 0x3F;
        sent[static_cast<size_t>(next)] = Now();
        peer.Send(m);
        ++next;
      }
      peer.Poll(Now());
      const auto& cmd = peer.actuator_target();
      if (cmd.count > 0) {
        const int k = static_cast<int>(std::lround(cmd.message.controls[0] * kScale));
        if (k >= 1 && k <= frames && !seen[static_cast<size_t>(k)]) {
          seen[static_cast<size_t>(k)] = 1;
          latency.push_back(cmd.time - sent[static_cast<size_t>(k)]);
        }
      }
      std::this_thread::sleep_for(std::chrono::microseconds(20));
    }
  });
  ex.Run();
  notifier.reset();
  stop = true;
  fcu.join();
  if (load.joinable()) load.join();
  for (double& l : latency) l *= 1e6;
  const sys::RealtimeStats& st = ex.Stats();
  std::string name = c.name;
  if (live == Live::kNoClient) name += " | live, no client";
  if (live == Live::kClient) name += " | live, 1 client";
  std::printf("%-56s %-7s commands for %5zu of %d frames  latency p50 %6.0f us  p99 %6.0f us  max %6.0f us"
              "  | loop lateness p99 %5.0f us  max %6.0f us  misses %lld\n",
              name.c_str(), loaded ? "loaded" : "idle", latency.size(), frames, spinner::study::Percentile(latency, 0.5),
              spinner::study::Percentile(latency, 0.99), spinner::study::Percentile(latency, 1.0), 1e6 * st.lateness.p99,
              1e6 * st.lateness.max, st.deadline_misses);
  if (stream) {
    const spinner::viewer::LiveStreamCounters n = stream->counters();
    std::printf("%-56s records written %llu, sent %llu, dropped %llu (queue full) %llu (too large)%s\n", "",
                static_cast<unsigned long long>(n.records_written), static_cast<unsigned long long>(n.records_sent),
                static_cast<unsigned long long>(n.dropped_queue_full),
                static_cast<unsigned long long>(n.dropped_too_large),
                reader ? (", client read " + std::to_string(reader->bytes()) + " bytes").c_str() : "");
  }
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 5.0;
  bool live = false;
  for (int i = 1; i < argc; ++i) {
    if (std::strcmp(argv[i], "--live") == 0) {
      live = true;
    } else {
      seconds = std::atof(argv[i]);
    }
  }
  std::printf("bench_fcu_latency: IMU frame arriving -> its rotor command leaving, UDP on 127.0.0.1, %.0f s per run\n",
              seconds);
  const Config configs[] = {
      {"flight rates (400/500/400 Hz)", 400, 500, 400, false},
      {"flight rates + NMPC share", 400, 500, 400, true},
      {"1 kHz chain", 1000, 1000, 1000, false},
      {"1 kHz chain + NMPC share", 1000, 1000, 1000, true},
      {"event-driven (spinner-fly)", 400, 0, 400, false, true},
      {"event-driven + NMPC, LIO share", 400, 0, 400, true, true},
      {"event-driven + NMPC, LIO in groups", 400, 0, 400, true, true, true},
      {"flight rates + NMPC, LIO in groups", 400, 500, 400, true, false, true},
  };
  if (live) {  // spinner-fly's chain and the polled flight rates, idle, with and without a viewer
    for (const Config* c : {&configs[6], &configs[0]}) {
      RunOne(*c, seconds, false, Live::kOff);
      RunOne(*c, seconds, false, Live::kNoClient);
      RunOne(*c, seconds, false, Live::kClient);
    }
    return 0;
  }
  for (const Config& c : configs) {
    RunOne(c, seconds, false);
    RunOne(c, seconds, true);
  }
  return 0;
}
