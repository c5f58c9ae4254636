#pragma once
/// @file
/// WebSocket framing (RFC 6455 section 5), server side: the header of a frame the server
/// sends (never masked, never fragmented), and the parsing of a frame a client sent.
///
/// @code
///   byte 0   FIN | RSV1..3 | opcode (4 bits)
///   byte 1   MASK | payload length (7 bits: 0..125, 126: u16 follows, 127: u64 follows)
///   [u16 or u64 length, network byte order]
///   [4-byte masking key]                 clients MUST mask, servers MUST NOT
///   payload                              client payload byte i is XORed with key[i % 4]
/// @endcode
/// A client frame is refused (status 1002, protocol error) if a reserved bit is set (no
/// extension is negotiated), it is not masked, its opcode is not one of 0, 1, 2, 8, 9, 10, a
/// control frame (8, 9, 10) is fragmented or longer than 125 bytes, or a 64-bit length has its
/// top bit set; it is refused with 1009 (message too big) if its payload exceeds the caller's
/// limit.

#include <cstddef>
#include <cstdint>
#include <string>

namespace spinner::viewer {

enum class WebSocketOpcode : std::uint8_t {
  kContinuation = 0x0,
  kText = 0x1,
  kBinary = 0x2,
  kClose = 0x8,
  kPing = 0x9,
  kPong = 0xA,
};

/// Close status codes (RFC 6455 section 7.4.1).
inline constexpr std::uint16_t kCloseNormal = 1000;
inline constexpr std::uint16_t kCloseGoingAway = 1001;
inline constexpr std::uint16_t kCloseProtocolError = 1002;
inline constexpr std::uint16_t kCloseTooBig = 1009;

/// The longest server frame header (2 + 8 bytes).
inline constexpr std::size_t kMaxServerHeaderBytes = 10;

/// Writes the header of an unmasked final frame of `payload_bytes` into `out`; returns its
/// length (2, 4 or 10).
std::size_t EncodeServerFrameHeader(WebSocketOpcode opcode, std::uint64_t payload_bytes,
                                    std::uint8_t out[kMaxServerHeaderBytes]);

/// One client frame at the start of a buffer.
struct ClientFrame {
  enum class Result { kIncomplete, kFrame, kError };
  Result result = Result::kIncomplete;
  bool fin = false;
  WebSocketOpcode opcode = WebSocketOpcode::kContinuation;
  std::size_t header_bytes = 0;     ///< up to the payload (the mask included)
  std::uint64_t payload_bytes = 0;
  std::uint8_t mask[4] = {0, 0, 0, 0};
  std::uint16_t close_code = 0;     ///< kError: the status to close with
  std::string error;                ///< kError: what is wrong
};

/// Parses the frame at `data` (kIncomplete until its header and payload are all there).
ClientFrame ParseClientFrame(const std::uint8_t* data, std::size_t size, std::uint64_t max_payload_bytes);

/// XORs `size` bytes in place with the 4-byte mask.
void Unmask(std::uint8_t* data, std::size_t size, const std::uint8_t mask[4]);

/// True if a Close frame's status code may be sent by a peer (1000-1003, 1007-1011,
/// 3000-4999; 1004-1006 and 1015 never go on the wire).
bool IsValidCloseCode(std::uint16_t code);

}  // namespace spinner::viewer
