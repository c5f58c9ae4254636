#pragma once
/// @file
/// SerialTransport: a ByteTransport over a termios serial device (a UART to the flight
/// controller, a USB CDC-ACM port, a pseudo-terminal in tests).
///
/// @code
///   device (e.g. /dev/ttyTHS1)  <----- bytes, 8N1, raw ----->  the peer
/// @endcode
/// Opened O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC and put in raw mode (cfmakeraw: no
/// echo, no line editing, no signals, no CR/LF or XON/XOFF translation: every byte passes
/// as is), 8 data bits, no parity, 1 stop bit, CLOCAL | CREAD, RTS/CTS flow control if
/// asked, at `baud`; pending input and output are discarded at open. Unlike UDP this is a
/// byte stream: Receive returns whatever has arrived (possibly part of a message, or
/// several), which MavlinkParser handles (it is streaming).
///
/// Send never blocks and never tears a message: it first writes out what is still pending
/// from an earlier Send; if something is still pending after that, the new message is
/// dropped whole (false, counted in send_dropped()). Otherwise it writes the message; if the
/// kernel takes none of it (its buffer is full) the message is dropped whole (false); if it
/// takes part, the rest is kept in a fixed buffer (kPendingCapacity bytes, more than any
/// MAVLink frame) and written by the next Send, Receive or Flush call, and Send returns true
/// -- the message will go out complete, a little later. A message whose rest does not fit
/// the buffer (longer than kPendingCapacity) leaves the peer a torn message: counted in
/// torn_messages(), Send returns false. Nothing is allocated per call.
///
/// Errors throw std::runtime_error naming the device and the errno text (open, a device
/// that is not a terminal, tcsetattr, a read or write error such as a USB adapter pulled
/// out); a baud rate the kernel has no constant for throws std::invalid_argument naming
/// the parameter and the supported rates. One thread at a time.

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "spinner/systems/hardware/byte_transport.h"

namespace spinner::systems::hardware {

struct SerialTransportParams {
  std::string device;              ///< e.g. "/dev/ttyUSB0"
  int baud = 921600;               ///< one of SerialTransport::SupportedBaudRates()
  bool hardware_flow_control = false;  ///< RTS/CTS
};

class SerialTransport final : public ByteTransport {
 public:
  static constexpr std::size_t kPendingCapacity = 4096;

  explicit SerialTransport(const SerialTransportParams& params);
  ~SerialTransport() override;

  bool Send(const std::uint8_t* data, std::size_t size) override;
  std::size_t Receive(std::uint8_t* buffer, std::size_t capacity) override;
  /// Writes what is pending from an earlier partial write; true when nothing is left.
  bool Flush();

  const SerialTransportParams& params() const { return params_; }
  /// "9600, 19200, ..., 4000000".
  static std::string SupportedBaudRates();
  std::size_t pending_bytes() const { return pending_size_; }
  std::uint64_t bytes_sent() const { return bytes_sent_; }
  std::uint64_t bytes_received() const { return bytes_received_; }
  std::uint64_t send_dropped() const { return send_dropped_; }
  std::uint64_t partial_writes() const { return partial_writes_; }
  std::uint64_t torn_messages() const { return torn_; }

 private:
  /// write() as much as the kernel takes now: the count, 0 if it takes nothing.
  std::size_t WriteSome(const std::uint8_t* data, std::size_t size);

  SerialTransportParams params_;
  int fd_ = -1;
  std::array<std::uint8_t, kPendingCapacity> pending_{};
  std::size_t pending_begin_ = 0, pending_size_ = 0;
  std::uint64_t bytes_sent_ = 0, bytes_received_ = 0, send_dropped_ = 0, partial_writes_ = 0, torn_ = 0;
};

}  // namespace spinner::systems::hardware
