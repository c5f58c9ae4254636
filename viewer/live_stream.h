#pragma once
/// @file
/// LiveStream: a RecordSink that streams the replay's records to browsers over a WebSocket on
/// loopback (docs/replay.md, "Live"), without ever holding up the thread that writes them.
///
/// @code
///   recorder (the real-time loop) --Write(layer, payload)--> [per-client queues] --> server
///   thread --> ws://127.0.0.1:PORT/live   each client: the manifest (text), then one binary
///                                          message a record: u8 layer code, 3 zero bytes, payload
/// @endcode
///
/// Write() copies the record into the queue of every open client and returns: no system call,
/// no lock, no allocation. Each client's queue is a single-producer single-consumer ring of
/// queue_bytes allocated (and touched) at construction; an entry is
/// `u32 n | u8 code, 0, 0, 0 | payload` (n = 4 + payload bytes, 4-byte aligned, so that the
/// prefix never wraps; the message may wrap and goes out in two pieces). The WebSocketServer's
/// thread pulls from the rings as fast as each socket takes bytes, and frees an entry once its
/// frame is in the socket.
/// @code
///   Write(layer, payload, bytes):            (one thread at a time: the recorder's)
///     records_written += 1
///     bytes > max_record_bytes: dropped_too_large += 1, return
///     for each open client q:  free = queue_bytes - (q.head - q.tail)
///       free < 8 + bytes: dropped_queue_full += 1 (that client misses it), next
///       copy the entry at q.head; q.head += 8 + bytes   (release: the sender may take it)
/// @endcode
/// A new client's ring starts empty, its manifest goes first; a client that leaves has what is
/// left in its ring counted as dropped_disconnected. A client that does not read fills its
/// socket, then its ring, then loses records; the others and the flight do not notice.
/// Write() throws std::invalid_argument for a payload that breaks the record contract (null,
/// shorter than its f64 time, not a multiple of 4): a recorder bug, found on its first record.

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "spinner/viewer/record_sink.h"
#include "spinner/viewer/websocket_server.h"

namespace spinner::viewer {

struct LiveStreamParams {
  WebSocketServerParams server;  ///< address, port (0: ephemeral), path "/live", max_clients
  /// A record with a longer payload is dropped (a 2000-point frame record is 28,040 bytes).
  std::size_t max_record_bytes = 262144;
  /// Each client's ring (a multiple of 4, at least 8 + max_record_bytes).
  std::size_t queue_bytes = 2u << 20;
  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// What a LiveStream did so far (each counter monotonic but clients_connected).
struct LiveStreamCounters {
  std::uint64_t records_written = 0;       ///< Write() calls with a valid payload
  std::uint64_t records_sent = 0;          ///< record messages written whole to a client's socket
  std::uint64_t dropped_too_large = 0;     ///< records over max_record_bytes (once each)
  std::uint64_t dropped_queue_full = 0;    ///< record copies a full client ring had no room for
  std::uint64_t dropped_disconnected = 0;  ///< record copies still queued when their client left
  int clients_connected = 0;               ///< clients past the handshake now
};

class LiveStream final : public RecordSink {
 public:
  /// Starts the server. `manifest_json` is docs/replay.md's manifest, sent first to every
  /// client; it must be a JSON object with "format": "spinner-replay" and "live": true.
  /// Throws std::invalid_argument for a bad parameter or manifest, std::runtime_error if the
  /// port cannot be had (its message names the address and the reason).
  explicit LiveStream(std::string manifest_json, const LiveStreamParams& params = {});
  ~LiveStream() override;
  LiveStream(const LiveStream&) = delete;
  LiveStream& operator=(const LiveStream&) = delete;

  void Write(Layer layer, const std::uint8_t* payload, std::size_t bytes) override;

  int port() const;
  std::string url() const;  ///< ws://127.0.0.1:PORT/live
  LiveStreamCounters counters() const;

 private:
  class Queues;
  std::unique_ptr<Queues> queues_;
  std::unique_ptr<WebSocketServer> server_;  // after queues_: stops before they go
};

}  // namespace spinner::viewer
