#pragma once
/// @file
/// The WebSocketServer's connections (internal to viewer/websocket_server.cc): one client from
/// accept to close, as functions the server's one thread calls -- Read() when its socket is
/// readable (the handshake head, then client frames: Ping -> Pong, Close -> Close echo, data
/// ignored, a bad frame -> Close 1002/1009), Flush() to write (a message in flight first, then
/// control frames, then messages pulled from the MessageSource). websocket_server.h states the
/// protocol.
/// @code
///   kFree --accept--> kHandshake --101--> kOpen --server stops: Close 1001--> kClosing
///                         |--HTTP error--> kRejecting --response out--> closed
///   kOpen/kClosing: peer's Close answered (or ours answered), a protocol error's Close out,
///   EOF, a socket error, or a deadline passed --> closed (kFree; source.OnClose if opened)
/// @endcode

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "spinner/viewer/websocket_frame.h"
#include "spinner/viewer/websocket_server.h"

namespace spinner::viewer::internal {

inline constexpr std::size_t kMaxHeadBytes = 8192;            ///< a longer request head: 431
inline constexpr std::size_t kMaxPendingControlBytes = 4096;  ///< beyond it, Pings go unanswered

/// What every connection shares: the parameters, the source, the server's counters.
struct ServerContext {
  const WebSocketServerParams* params = nullptr;
  MessageSource* source = nullptr;
  std::atomic<int> clients_open{0};
  std::atomic<std::uint64_t> accepted{0}, rejected{0}, messages_sent{0}, protocol_errors{0};
};

struct Connection {
  enum class State { kFree, kHandshake, kOpen, kClosing, kRejecting };
  int id = 0;                        // its slot: the client id the source sees
  State state = State::kFree;
  int fd = -1;
  double deadline = 0;               // handshake or close timeout (0: none)
  std::vector<std::uint8_t> in;      // received, not yet consumed (fixed capacity)
  std::size_t in_size = 0;
  std::string control;               // 101 or HTTP error, Pong, Close: sent between messages
  std::size_t control_sent = 0;
  bool close_after_control = false;  // the TCP close once `control` is out
  bool opened = false;               // source->OnOpen was called
  bool close_sent = false;
  bool fragmented = false;           // inside a client's fragmented data message
  bool in_flight = false;            // a message lent by Front, partly written
  std::uint8_t header[kMaxServerHeaderBytes] = {};
  std::size_t header_bytes = 0;
  WebSocketMessage message;
  std::size_t sent = 0;

  bool wants_write() const { return in_flight || control_sent < control.size(); }
};

/// The steady clock in seconds (deadlines).
double NowSeconds();
/// Reads what the socket has (bounded) and acts on it.
void Read(Connection& c, ServerContext& ctx);
/// Writes what is pending, pulling messages while the socket takes them (bounded).
void Flush(Connection& c, ServerContext& ctx);
/// Queues a Close frame (no message is pulled after it).
void AppendClose(Connection& c, std::uint16_t code, const std::string& reason);
/// Closes the socket and frees the slot (source.OnClose if it was opened).
void CloseConnection(Connection& c, ServerContext& ctx);

}  // namespace spinner::viewer::internal
