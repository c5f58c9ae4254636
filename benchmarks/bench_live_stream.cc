// bench_live_stream: the cost of LiveStream::Write() (viewer/live_stream.h) on the thread that
// records, for a poses record (104 bytes) and a 2000-point frames record (28,040 bytes), with
// 0, 1 and 2 connected clients that read as fast as they can (raw sockets on 127.0.0.1, one
// thread each, discarding what they read).
//
// Write() copies the record into each open client's ring or, when the ring is full, drops it
// for that client. BM_LiveStreamWrite measures the copy: 400 batches of writes that fit the
// ring (64 poses or 32 frames), each timed alone, with an untimed wait between them for the
// server thread to send the batch; `ns_per_record` is the median batch's time per record, and
// `dropped` the fraction of copies dropped (0 when the wait works). BM_LiveStreamWriteSaturated
// writes back to back, faster than loopback drains, so that nearly every copy takes the drop
// path: the cost of Write() when the viewer cannot keep up.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <memory>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>

#include "spinner/viewer/live_stream.h"

namespace spinner::viewer {
namespace {

const char kManifest[] = R"({"format": "spinner-replay", "version": 1, "live": true, "layers": {}})";

// A client that upgrades and then reads and discards everything until stopped.
class Reader {
 public:
  explicit Reader(int port) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (fd_ < 0 || ::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
      throw std::runtime_error("bench_live_stream: cannot connect to 127.0.0.1:" + std::to_string(port));
    }
    const std::string request =
        "GET /live HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
        "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\n\r\n";
    if (::send(fd_, request.data(), request.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(request.size())) {
      throw std::runtime_error("bench_live_stream: cannot send the upgrade request");
    }
    thread_ = std::thread([this] {
      std::vector<std::uint8_t> buffer(1 << 16);
      while (!stop_.load(std::memory_order_relaxed)) {
        pollfd p{fd_, POLLIN, 0};
        if (::poll(&p, 1, 20) <= 0) continue;
        if (::recv(fd_, buffer.data(), buffer.size(), 0) <= 0) break;
      }
    });
  }
  ~Reader() {
    stop_ = true;
    thread_.join();
    ::close(fd_);
  }

 private:
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

void WaitForClients(const LiveStream& s, int n) {
  for (int i = 0; i < 5000 && s.counters().clients_connected != n; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(1));
  }
  if (s.counters().clients_connected != n) throw std::runtime_error("bench_live_stream: clients did not connect");
}

std::uint64_t Queued(const LiveStreamCounters& c, int clients) {
  return c.records_written * static_cast<std::uint64_t>(clients) - c.records_sent - c.dropped_queue_full;
}

void BM_LiveStreamWrite(benchmark::State& state) {
  const std::size_t bytes = static_cast<std::size_t>(state.range(0));
  const int clients = static_cast<int>(state.range(1));
  const int batch = bytes > 104 ? 32 : 64;
  LiveStream stream(kManifest);
  std::vector<std::unique_ptr<Reader>> readers;
  for (int i = 0; i < clients; ++i) readers.push_back(std::make_unique<Reader>(stream.port()));
  WaitForClients(stream, clients);
  std::vector<std::uint8_t> payload(bytes);
  for (std::size_t i = 0; i < bytes; ++i) payload[i] = static_cast<std::uint8_t>(i * 31);
  const Layer layer = bytes > 104 ? Layer::kFrames : Layer::kPoses;
  const LiveStreamCounters before = stream.counters();
  std::vector<double> batch_s;
  batch_s.reserve(400);
  for (auto _ : state) {
    // Untimed: the server thread sends the last batch (it looks every poll period, 5 ms).
    while (Queued(stream.counters(), clients) > 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
    const auto t0 = std::chrono::steady_clock::now();
    for (int k = 0; k < batch; ++k) stream.Write(layer, payload.data(), payload.size());
    benchmark::ClobberMemory();
    const double dt = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    batch_s.push_back(dt);
    state.SetIterationTime(dt);
  }
  const LiveStreamCounters after = stream.counters();
  const double records = static_cast<double>(state.iterations()) * batch;
  // The median batch: on a shared machine a preempted batch would dominate the mean.
  std::sort(batch_s.begin(), batch_s.end());
  state.counters["ns_per_record"] = batch_s.empty() ? 0 : 1e9 * batch_s[batch_s.size() / 2] / batch;
  state.counters["dropped"] =
      clients > 0 ? static_cast<double>(after.dropped_queue_full - before.dropped_queue_full) / (records * clients) : 0;
  state.SetLabel(std::string(bytes > 104 ? "frame record" : "pose record") + ", " + std::to_string(clients) +
                 " reading client" + (clients == 1 ? "" : "s") + ", batches of " + std::to_string(batch));
}
// A fixed count of batches: each waits up to a poll period for the sender.
BENCHMARK(BM_LiveStreamWrite)->ArgsProduct({{104, 28040}, {0, 1, 2}})->UseManualTime()->Iterations(400)
    ->Unit(benchmark::kMicrosecond);

void BM_LiveStreamWriteSaturated(benchmark::State& state) {
  const std::size_t bytes = static_cast<std::size_t>(state.range(0));
  const int clients = static_cast<int>(state.range(1));
  LiveStream stream(kManifest);
  std::vector<std::unique_ptr<Reader>> readers;
  for (int i = 0; i < clients; ++i) readers.push_back(std::make_unique<Reader>(stream.port()));
  WaitForClients(stream, clients);
  std::vector<std::uint8_t> payload(bytes);
  for (std::size_t i = 0; i < bytes; ++i) payload[i] = static_cast<std::uint8_t>(i * 31);
  const Layer layer = bytes > 104 ? Layer::kFrames : Layer::kPoses;
  const LiveStreamCounters before = stream.counters();
  for (auto _ : state) {
    stream.Write(layer, payload.data(), payload.size());
    benchmark::ClobberMemory();
  }
  const LiveStreamCounters after = stream.counters();
  const double copies = static_cast<double>(state.iterations()) * clients;
  state.counters["dropped"] = copies > 0 ? static_cast<double>(after.dropped_queue_full - before.dropped_queue_full) / copies : 0;
  state.counters["sent"] = copies > 0 ? static_cast<double>(after.records_sent - before.records_sent) / copies : 0;
  state.SetLabel(std::string(bytes > 104 ? "frame record" : "pose record") + ", " + std::to_string(clients) +
                 " reading client" + (clients == 1 ? "" : "s"));
}
BENCHMARK(BM_LiveStreamWriteSaturated)->ArgsProduct({{104, 28040}, {1, 2}})->Unit(benchmark::kNanosecond);

}  // namespace
}  // namespace spinner::viewer

BENCHMARK_MAIN();
