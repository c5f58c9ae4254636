#include "spinner/viewer/live_stream.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <stdexcept>
#include <vector>

#include <nlohmann/json.hpp>

namespace spinner::viewer {
namespace {

constexpr std::size_t kEntryOverhead = 8;  // u32 n, then the layer code and three zero bytes

[[noreturn]] void Invalid(const char* field, const std::string& why, std::size_t value) {
  throw std::invalid_argument("LiveStreamParams: " + std::string(field) + " " + why + ", got " +
                              std::to_string(value));
}

// Counters written by one thread, read by any: a relaxed load and store (no locked add).
void Bump(std::atomic<std::uint64_t>& counter, std::uint64_t by = 1) {
  counter.store(counter.load(std::memory_order_relaxed) + by, std::memory_order_relaxed);
}

// One client's ring: Write() is the producer, the server's thread the consumer.
struct Ring {
  std::uint8_t* bytes = nullptr;
  std::size_t capacity = 0;
  alignas(64) std::atomic<std::uint64_t> head{0};  // producer's
  alignas(64) std::atomic<std::uint64_t> tail{0};  // consumer's
  std::atomic<bool> open{false};
  // The consumer's own.
  bool manifest_pending = false;
  bool manifest_lent = false;
  std::uint64_t lent_bytes = 0;
};

}  // namespace

void LiveStreamParams::Validate() const {
  server.Validate();
  if (max_record_bytes < 8 || max_record_bytes % 4 != 0 || max_record_bytes > (1u << 30)) {
    Invalid("max_record_bytes", "must be a multiple of 4 in 8..2^30 (a payload starts with its f64 time)",
            max_record_bytes);
  }
  if (queue_bytes % 4 != 0 || queue_bytes < kEntryOverhead + max_record_bytes) {
    Invalid("queue_bytes", "must be a multiple of 4 holding at least one largest record (8 + max_record_bytes = " +
                               std::to_string(kEntryOverhead + max_record_bytes) + ")",
            queue_bytes);
  }
}

class LiveStream::Queues final : public MessageSource {
 public:
  Queues(std::string manifest, const LiveStreamParams& p)
      : manifest_(std::move(manifest)),
        max_record_bytes_(p.max_record_bytes),
        count_(static_cast<std::size_t>(p.server.max_clients)),
        storage_(count_ * p.queue_bytes, 0),  // zero-filled: every page touched now, not in Write()
        rings_(new Ring[count_]) {
    for (std::size_t i = 0; i < count_; ++i) {
      rings_[i].bytes = storage_.data() + i * p.queue_bytes;
      rings_[i].capacity = p.queue_bytes;
    }
  }

  void Write(Layer layer, const std::uint8_t* payload, std::size_t bytes) {
    if (payload == nullptr || bytes < 8 || bytes % 4 != 0) {
      throw std::invalid_argument("LiveStream::Write: the " + std::string(LayerName(layer)) + " record's payload (" +
                                  (payload == nullptr ? std::string("null") : std::to_string(bytes) + " bytes") +
                                  ") must start with its f64 time and be a multiple of 4 bytes (docs/replay.md)");
    }
    Bump(written_);
    if (bytes > max_record_bytes_) {
      Bump(too_large_);
      return;
    }
    const std::uint64_t entry = kEntryOverhead + bytes;
    const std::uint32_t n = static_cast<std::uint32_t>(4 + bytes);
    const std::uint8_t code[4] = {static_cast<std::uint8_t>(layer), 0, 0, 0};
    for (std::size_t i = 0; i < count_; ++i) {
      Ring& q = rings_[i];
      if (!q.open.load(std::memory_order_acquire)) continue;
      const std::uint64_t h = q.head.load(std::memory_order_relaxed);
      const std::uint64_t t = q.tail.load(std::memory_order_acquire);
      if (q.capacity - (h - t) < entry) {
        Bump(queue_full_);
        continue;
      }
      std::size_t at = static_cast<std::size_t>(h % q.capacity);
      std::memcpy(q.bytes + at, &n, 4);  // 4-byte aligned entries: prefix and code never wrap
      at = (at + 4) % q.capacity;
      std::memcpy(q.bytes + at, code, 4);
      at = (at + 4) % q.capacity;
      const std::size_t first = std::min(bytes, q.capacity - at);
      std::memcpy(q.bytes + at, payload, first);
      std::memcpy(q.bytes, payload + first, bytes - first);
      q.head.store(h + entry, std::memory_order_release);
    }
  }

  void OnOpen(int client) override {
    Ring& q = rings_[static_cast<std::size_t>(client)];
    q.tail.store(q.head.load(std::memory_order_acquire), std::memory_order_release);
    q.manifest_pending = true;
    q.manifest_lent = false;
    q.open.store(true, std::memory_order_release);
    clients_.fetch_add(1);
  }

  void OnClose(int client) override {
    Ring& q = rings_[static_cast<std::size_t>(client)];
    q.open.store(false, std::memory_order_release);
    const std::uint64_t h = q.head.load(std::memory_order_acquire);
    std::uint64_t t = q.tail.load(std::memory_order_relaxed), left = 0;
    while (t != h) {
      std::uint32_t n = 0;
      std::memcpy(&n, q.bytes + t % q.capacity, 4);
      t += 4 + n;
      ++left;
    }
    q.tail.store(h, std::memory_order_release);
    dropped_disconnected_.fetch_add(left);
    clients_.fetch_sub(1);
  }

  bool Front(int client, WebSocketMessage* message) override {
    Ring& q = rings_[static_cast<std::size_t>(client)];
    if (q.manifest_pending) {
      message->opcode = WebSocketOpcode::kText;
      message->data[0] = reinterpret_cast<const std::uint8_t*>(manifest_.data());
      message->size[0] = manifest_.size();
      message->data[1] = nullptr;
      message->size[1] = 0;
      q.manifest_lent = true;
      return true;
    }
    const std::uint64_t h = q.head.load(std::memory_order_acquire);
    const std::uint64_t t = q.tail.load(std::memory_order_relaxed);
    if (h == t) return false;
    std::uint32_t n = 0;
    std::size_t at = static_cast<std::size_t>(t % q.capacity);
    std::memcpy(&n, q.bytes + at, 4);
    at = (at + 4) % q.capacity;
    const std::size_t first = std::min<std::size_t>(n, q.capacity - at);
    message->opcode = WebSocketOpcode::kBinary;
    message->data[0] = q.bytes + at;
    message->size[0] = first;
    message->data[1] = q.bytes;
    message->size[1] = n - first;
    q.lent_bytes = 4 + n;
    return true;
  }

  void Pop(int client) override {
    Ring& q = rings_[static_cast<std::size_t>(client)];
    if (q.manifest_lent) {
      q.manifest_lent = q.manifest_pending = false;
      return;
    }
    q.tail.store(q.tail.load(std::memory_order_relaxed) + q.lent_bytes, std::memory_order_release);
    sent_.fetch_add(1, std::memory_order_relaxed);
  }

  LiveStreamCounters counters() const {
    LiveStreamCounters c;
    c.records_written = written_.load(std::memory_order_relaxed);
    c.records_sent = sent_.load(std::memory_order_relaxed);
    c.dropped_too_large = too_large_.load(std::memory_order_relaxed);
    c.dropped_queue_full = queue_full_.load(std::memory_order_relaxed);
    c.dropped_disconnected = dropped_disconnected_.load(std::memory_order_relaxed);
    c.clients_connected = clients_.load();
    return c;
  }

 private:
  const std::string manifest_;
  const std::size_t max_record_bytes_;
  const std::size_t count_;
  std::vector<std::uint8_t> storage_;
  std::unique_ptr<Ring[]> rings_;
  // Write()'s (one writer each).
  std::atomic<std::uint64_t> written_{0}, too_large_{0}, queue_full_{0};
  // The server thread's.
  std::atomic<std::uint64_t> sent_{0}, dropped_disconnected_{0};
  std::atomic<int> clients_{0};
};

namespace {

void CheckManifest(const std::string& text) {
  nlohmann::json m;
  try {
    m = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw std::invalid_argument(std::string("LiveStream: the manifest is not JSON: ") + e.what());
  }
  if (!m.is_object()) throw std::invalid_argument("LiveStream: the manifest must be a JSON object");
  if (!m.contains("format") || m["format"] != "spinner-replay") {
    throw std::invalid_argument("LiveStream: the manifest's \"format\" must be \"spinner-replay\" (docs/replay.md)");
  }
  if (!m.contains("live") || m["live"] != true) {
    throw std::invalid_argument("LiveStream: the manifest must say \"live\": true (docs/replay.md, Live)");
  }
}

}  // namespace

LiveStream::LiveStream(std::string manifest_json, const LiveStreamParams& params) {
  params.Validate();
  CheckManifest(manifest_json);
  queues_ = std::make_unique<Queues>(std::move(manifest_json), params);
  server_ = std::make_unique<WebSocketServer>(params.server, queues_.get());
}

LiveStream::~LiveStream() { server_.reset(); }

void LiveStream::Write(Layer layer, const std::uint8_t* payload, std::size_t bytes) {
  queues_->Write(layer, payload, bytes);
}

int LiveStream::port() const { return server_->port(); }
std::string LiveStream::url() const { return server_->url(); }
LiveStreamCounters LiveStream::counters() const { return queues_->counters(); }

}  // namespace spinner::viewer
