#pragma once
/// @file
/// ByteTransport: what a MavlinkLink needs of a wire -- send a chunk, read what has arrived.
/// UdpTransport (udp_transport.h) is one; a serial (termios) transport is another.

#include <cstddef>
#include <cstdint>

namespace spinner::systems::hardware {

class ByteTransport {
 public:
  virtual ~ByteTransport() = default;
  ByteTransport(const ByteTransport&) = delete;
  ByteTransport& operator=(const ByteTransport&) = delete;

  /// Sends `size` bytes as one unit (a datagram). Never blocks: returns false when the
  /// bytes could not go out now (no peer known yet, or the kernel's buffer is full); the
  /// caller counts it. Throws std::runtime_error on a real error.
  virtual bool Send(const std::uint8_t* data, std::size_t size) = 0;
  /// Copies what has arrived (one datagram, at most `capacity` bytes) to `buffer` and
  /// returns its length; 0 when nothing is there. Never blocks.
  virtual std::size_t Receive(std::uint8_t* buffer, std::size_t capacity) = 0;

 protected:
  ByteTransport() = default;
};

}  // namespace spinner::systems::hardware
