#pragma once
/// @file
/// WebSocketServer: a small RFC 6455 server on loopback that sends messages to several
/// clients -- the transport of the live stream (docs/replay.md, "Live").
///
/// @code
///   127.0.0.1:port  <-- TCP -->  clients: GET <path> upgrade (websocket_handshake.h),
///   (port 0: ephemeral, port())  then server->client text/binary frames (unmasked, one frame
///                                a message), client->server masked frames (websocket_frame.h)
/// @endcode
///
/// What goes out comes from a MessageSource, pulled by the server's one thread: for each open
/// client whose socket can take more, Front(client) lends the next message (its bytes stay
/// valid until Pop(client)), the thread writes its frame header and payload with non-blocking
/// sendmsg() (resuming partial writes), and calls Pop(client) once the whole frame is in the
/// socket. A client that does not read therefore only stops being asked for messages; the
/// source decides what to drop. The thread:
/// @code
///   loop until stopped:
///     poll(listening socket, wake eventfd, every connection; POLLOUT where bytes are pending),
///          timeout poll_period_s while a client is open (messages are pulled then), else 50 ms
///     accept (a connection over max_clients is answered 503 and closed)
///     read: the handshake head (up to 8 KiB, else 431) -> ParseUpgradeRequest -> 101 and
///           source.OnOpen(client), or the HTTP error and close; client frames: Ping -> Pong
///           (same payload), Close -> Close echoing its code, then the TCP close; Text, Binary
///           and continuations are read and ignored; a bad frame -> Close 1002/1009
///     write: a message in flight first, then control frames (101, Pong, Close), then
///           Front/Pop until the socket is full, the source is empty, or 256 messages
///     a handshake not done within handshake_timeout_s, or a Close we sent and the peer did not
///     answer within close_timeout_s: the connection is closed
///   stop: Close 1001 (going away) to every open client, at most close_timeout_s for the
///         answers, then every socket is closed
/// @endcode
/// One connection's part of this (handshake, client frames, writes) is websocket_connection.h.
/// A client gone (EOF, reset, closed) gets source.OnClose(client); client ids are slots
/// 0..max_clients-1, reused. All MessageSource calls come from the server's thread.
/// Construction throws std::invalid_argument (a parameter, named) or std::runtime_error (the
/// address and the errno text, e.g. "Address already in use" for a port another program holds).

#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

#include "spinner/viewer/websocket_frame.h"

namespace spinner::viewer {

struct WebSocketServerParams {
  std::string address = "127.0.0.1";  ///< a numeric IPv4 loopback address (127.x.y.z)
  int port = 0;                        ///< 0: an ephemeral port (port() tells which)
  std::string path = "/live";          ///< the upgrade request's path
  int max_clients = 4;                 ///< open connections at once (1..64)
  double poll_period_s = 0.005;        ///< how often, with a client open, messages are pulled
  double handshake_timeout_s = 2.0;    ///< from accept to a complete request head
  double close_timeout_s = 1.0;        ///< from our Close to the peer's
  std::size_t max_client_payload_bytes = 4096;  ///< a longer client frame: Close 1009 (>= 125)
  int send_buffer_bytes = 262144;      ///< SO_SNDBUF per client (0: the system's default)
  /// Throws std::invalid_argument naming the first bad field.
  void Validate() const;
};

/// A message to send, in at most two pieces (a ring buffer's wrap) sent back to back.
struct WebSocketMessage {
  WebSocketOpcode opcode = WebSocketOpcode::kBinary;  ///< kText or kBinary
  const std::uint8_t* data[2] = {nullptr, nullptr};
  std::size_t size[2] = {0, 0};
};

/// What the server sends, and to whom; called on the server's thread only.
class MessageSource {
 public:
  virtual ~MessageSource() = default;
  /// `client` completed its handshake (before its 101 is written).
  virtual void OnOpen(int client) = 0;
  /// `client` is gone; a message lent to it and not popped is abandoned.
  virtual void OnClose(int client) = 0;
  /// The next message for `client`, or false if there is none now. It stays valid until
  /// Pop(client); Front is not called again for `client` before that.
  virtual bool Front(int client, WebSocketMessage* message) = 0;
  /// The message Front lent was written to the socket whole.
  virtual void Pop(int client) = 0;
};

class WebSocketServer {
 public:
  /// Validates, listens and starts the thread. `source` must outlive the server.
  WebSocketServer(const WebSocketServerParams& params, MessageSource* source);
  /// Stops the thread (the close handshake with each client, bounded by close_timeout_s).
  ~WebSocketServer();
  WebSocketServer(const WebSocketServer&) = delete;
  WebSocketServer& operator=(const WebSocketServer&) = delete;

  /// The bound port.
  int port() const;
  /// ws://address:port/path
  std::string url() const;
  /// Makes the thread look for messages now rather than at its next poll period (a write to
  /// an eventfd; thread-safe).
  void Wake();

  int clients_open() const;                    ///< handshakes done, not yet closed
  std::uint64_t connections_accepted() const;  ///< TCP connections accepted
  std::uint64_t handshakes_rejected() const;   ///< answered with an HTTP error (or 503)
  std::uint64_t messages_sent() const;         ///< messages popped (written whole)
  std::uint64_t protocol_errors() const;       ///< connections closed with 1002 or 1009

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace spinner::viewer
