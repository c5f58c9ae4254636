#include "spinner/viewer/websocket_frame.h"

namespace spinner::viewer {
namespace {

ClientFrame Error(std::uint16_t code, std::string what) {
  ClientFrame f;
  f.result = ClientFrame::Result::kError;
  f.close_code = code;
  f.error = std::move(what);
  return f;
}

}  // namespace

std::size_t EncodeServerFrameHeader(WebSocketOpcode opcode, std::uint64_t payload_bytes,
                                    std::uint8_t out[kMaxServerHeaderBytes]) {
  out[0] = static_cast<std::uint8_t>(0x80 | static_cast<std::uint8_t>(opcode));
  if (payload_bytes < 126) {
    out[1] = static_cast<std::uint8_t>(payload_bytes);
    return 2;
  }
  if (payload_bytes <= 0xFFFF) {
    out[1] = 126;
    out[2] = static_cast<std::uint8_t>(payload_bytes >> 8);
    out[3] = static_cast<std::uint8_t>(payload_bytes);
    return 4;
  }
  out[1] = 127;
  for (int i = 0; i < 8; ++i) out[2 + i] = static_cast<std::uint8_t>(payload_bytes >> (56 - 8 * i));
  return 10;
}

ClientFrame ParseClientFrame(const std::uint8_t* data, std::size_t size, std::uint64_t max_payload_bytes) {
  ClientFrame f;
  if (size < 2) return f;
  f.fin = (data[0] & 0x80) != 0;
  if ((data[0] & 0x70) != 0) return Error(kCloseProtocolError, "a reserved bit is set (no extension was negotiated)");
  const std::uint8_t op = data[0] & 0x0F;
  if (op != 0x0 && op != 0x1 && op != 0x2 && op != 0x8 && op != 0x9 && op != 0xA) {
    return Error(kCloseProtocolError, "unknown opcode " + std::to_string(op));
  }
  f.opcode = static_cast<WebSocketOpcode>(op);
  if ((data[1] & 0x80) == 0) return Error(kCloseProtocolError, "a client frame is not masked");
  std::uint64_t length = data[1] & 0x7F;
  std::size_t at = 2;
  if (length == 126) {
    if (size < 4) return f;
    length = (static_cast<std::uint64_t>(data[2]) << 8) | data[3];
    at = 4;
  } else if (length == 127) {
    if (size < 10) return f;
    length = 0;
    for (int i = 0; i < 8; ++i) length = (length << 8) | data[2 + i];
    if ((length >> 63) != 0) return Error(kCloseProtocolError, "a 64-bit payload length has its top bit set");
    at = 10;
  }
  const bool control = (op & 0x8) != 0;
  if (control && (!f.fin || length > 125)) {
    return Error(kCloseProtocolError, "a control frame (opcode " + std::to_string(op) +
                                          ") is fragmented or longer than 125 bytes");
  }
  if (length > max_payload_bytes) {
    return Error(kCloseTooBig, "a client frame of " + std::to_string(length) + " bytes exceeds the limit of " +
                                   std::to_string(max_payload_bytes));
  }
  if (size < at + 4) return f;
  for (int i = 0; i < 4; ++i) f.mask[i] = data[at + static_cast<std::size_t>(i)];
  at += 4;
  if (size - at < length) return f;
  f.header_bytes = at;
  f.payload_bytes = length;
  f.result = ClientFrame::Result::kFrame;
  return f;
}

void Unmask(std::uint8_t* data, std::size_t size, const std::uint8_t mask[4]) {
  for (std::size_t i = 0; i < size; ++i) data[i] ^= mask[i & 3];
}

bool IsValidCloseCode(std::uint16_t code) {
  if (code >= 3000 && code <= 4999) return true;
  return (code >= 1000 && code <= 1003) || (code >= 1007 && code <= 1011);
}

}  // namespace spinner::viewer
