#pragma once
/// @file
/// UdpTransport: a non-blocking UDP socket for MAVLink (and any datagram protocol).
///
/// @code
///   bind_address:bind_port  <----- datagrams ----->  remote_address:remote_port
///   (port 0: ephemeral,                              (empty remote_address: reply to
///    see local_port())                                the last sender)
/// @endcode
/// IPv4 ("127.0.0.1") and IPv6 ("::1") numeric addresses; the remote must be of the
/// bind address's family. Send() is one sendto(), Receive() one recvfrom() with
/// MSG_DONTWAIT semantics (the socket is O_NONBLOCK): neither ever waits. A datagram
/// longer than the caller's buffer is cut to it and counted (truncated_datagrams()).
/// With a fixed remote (remote_address, or SetRemote), Receive() takes datagrams from that
/// address and port only; with lock_to_first_sender and no fixed remote, the first sender
/// becomes the fixed remote. Anything from elsewhere is read, dropped and counted
/// (foreign_datagrams()): a stranger on the port can neither feed the parser nor, by
/// arriving, look like the peer being alive. One Receive() skips at most
/// kMaxForeignPerReceive of them (then returns 0), so that a flood cannot hold the caller. Without either, every sender is accepted and
/// the last one is replied to.
/// Nothing is allocated per datagram: addresses live in fixed sockaddr_storage members.
/// Errors throw std::runtime_error naming the address and the errno text. One thread
/// at a time.

#include <sys/socket.h>

#include <cstddef>
#include <cstdint>
#include <string>

#include "spinner/systems/hardware/byte_transport.h"

namespace spinner::systems::hardware {

struct UdpTransportParams {
  std::string bind_address = "127.0.0.1";
  int bind_port = 0;               ///< 0: an ephemeral port (local_port() tells which)
  std::string remote_address;      ///< empty: reply to whoever sent last
  int remote_port = 0;             ///< required (1..65535) when remote_address is set
  /// Without a remote_address: the first datagram's sender becomes the fixed remote.
  bool lock_to_first_sender = false;
  /// The socket's receive buffer (SO_RCVBUF), bytes: what the kernel holds while the reader is
  /// not scheduled (a Mid-360 sends ~2,100 point datagrams/s; the default ~200 KiB holds tens
  /// of milliseconds of them). 0 keeps the system's default. Beyond net.core.rmem_max the
  /// kernel caps it unless the process may force it (CAP_NET_ADMIN: SO_RCVBUFFORCE is tried
  /// first); receive_buffer_bytes() says what it got. Must be 0..1 GiB.
  int receive_buffer_bytes = 0;
};

class UdpTransport final : public ByteTransport {
 public:
  static constexpr int kMaxForeignPerReceive = 256;

  /// Opens and binds the socket. Throws std::invalid_argument naming the parameter for a
  /// malformed address or port, std::runtime_error (address and errno text) if the socket
  /// cannot be made or bound.
  explicit UdpTransport(const UdpTransportParams& params);
  ~UdpTransport() override;

  bool Send(const std::uint8_t* data, std::size_t size) override;
  std::size_t Receive(std::uint8_t* buffer, std::size_t capacity) override;

  const UdpTransportParams& params() const { return params_; }
  /// The bound port (the ephemeral one the kernel chose when bind_port was 0).
  int local_port() const { return local_port_; }
  /// The receive buffer the kernel granted (SO_RCVBUF as read back: Linux reports twice the
  /// payload it reserves, bookkeeping included).
  int receive_buffer_bytes() const;
  /// The socket, for poll() by a thread that wakes an executor when datagrams arrive
  /// (never read from it there: Receive() stays the one reader).
  int fd() const { return fd_; }
  /// True once a remote is known (configured, or a datagram has arrived).
  bool has_remote() const { return has_remote_; }
  /// Sets (or replaces) the fixed remote; throws like the constructor.
  void SetRemote(const std::string& address, int port);

  std::uint64_t datagrams_sent() const { return sent_; }
  std::uint64_t datagrams_received() const { return received_; }
  /// Sends that could not go out now (no remote yet, or EAGAIN/ENOBUFS).
  std::uint64_t send_dropped() const { return send_dropped_; }
  std::uint64_t truncated_datagrams() const { return truncated_; }
  /// Datagrams dropped because they came from another address or port than the fixed remote.
  std::uint64_t foreign_datagrams() const { return foreign_; }

 private:
  std::string Where() const;
  bool FromRemote(const sockaddr_storage& from) const;

  UdpTransportParams params_;
  int fd_ = -1;
  int family_ = 0;
  int local_port_ = 0;
  bool fixed_remote_ = false;
  bool has_remote_ = false;
  sockaddr_storage remote_{};
  socklen_t remote_length_ = 0;
  std::uint64_t sent_ = 0, received_ = 0, send_dropped_ = 0, truncated_ = 0, foreign_ = 0;
};

}  // namespace spinner::systems::hardware
