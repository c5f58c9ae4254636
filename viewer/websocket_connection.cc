#include "spinner/viewer/websocket_connection.h"

#include <sys/socket.h>
#include <sys/uio.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <cstring>
#include <string_view>

#include "spinner/viewer/websocket_handshake.h"

namespace spinner::viewer::internal {
namespace {

constexpr int kMaxMessagesPerFlush = 256;
constexpr int kMaxReadsPerPoll = 8;

enum class SendResult { kDone, kBlocked, kGone };

void Handshake(Connection& c, ServerContext& ctx);
void Reject(Connection& c, ServerContext& ctx, int status, const std::string& reason);
void Frames(Connection& c, ServerContext& ctx);
void PeerClose(Connection& c, ServerContext& ctx, const std::uint8_t* payload, std::size_t length);
void Fail(Connection& c, ServerContext& ctx, std::uint16_t code, const std::string& why);
void AppendControl(Connection& c, WebSocketOpcode opcode, const std::uint8_t* payload, std::size_t length);
SendResult SendMessage(Connection& c, ServerContext& ctx);
SendResult SendControl(Connection& c, ServerContext& ctx);

void Handshake(Connection& c, ServerContext& ctx) {
  const std::string_view got(reinterpret_cast<const char*>(c.in.data()), c.in_size);
  const std::size_t end = got.find("\r\n\r\n");
  if (end == std::string_view::npos) {
    if (c.in_size >= kMaxHeadBytes) {
      Reject(c, ctx, 431, "the request head exceeds " + std::to_string(kMaxHeadBytes) + " bytes");
    }
    return;
  }
  const UpgradeDecision d = ParseUpgradeRequest(got.substr(0, end + 4), ctx.params->path);
  if (d.status != 101) {
    Reject(c, ctx, d.status, d.reason);
    return;
  }
  const std::size_t rest = c.in_size - (end + 4);
  std::memmove(c.in.data(), c.in.data() + end + 4, rest);
  c.in_size = rest;
  c.control += AcceptResponse(d.key);
  c.state = Connection::State::kOpen;
  c.deadline = 0;
  c.opened = true;
  ctx.clients_open.fetch_add(1);
  ctx.source->OnOpen(c.id);
  if (c.in_size > 0) Frames(c, ctx);  // frames that came with the head
}

void Reject(Connection& c, ServerContext& ctx, int status, const std::string& reason) {
  c.control = ErrorResponse(status, reason);
  c.control_sent = 0;
  c.state = Connection::State::kRejecting;
  c.close_after_control = true;
  c.in_size = 0;
  c.deadline = NowSeconds() + ctx.params->close_timeout_s;
  ctx.rejected.fetch_add(1, std::memory_order_relaxed);
}

void Frames(Connection& c, ServerContext& ctx) {
  std::size_t pos = 0;
  while (c.state != Connection::State::kFree && !c.close_after_control) {
    const ClientFrame f = ParseClientFrame(c.in.data() + pos, c.in_size - pos, ctx.params->max_client_payload_bytes);
    if (f.result == ClientFrame::Result::kIncomplete) break;
    if (f.result == ClientFrame::Result::kError) {
      Fail(c, ctx, f.close_code, f.error);
      break;
    }
    std::uint8_t* payload = c.in.data() + pos + f.header_bytes;
    const std::size_t length = static_cast<std::size_t>(f.payload_bytes);
    Unmask(payload, length, f.mask);
    pos += f.header_bytes + length;
    switch (f.opcode) {
      case WebSocketOpcode::kText:
      case WebSocketOpcode::kBinary:  // nothing is read from clients: ignored
        if (c.fragmented) {
          Fail(c, ctx, kCloseProtocolError, "a new data message began inside a fragmented one");
        } else {
          c.fragmented = !f.fin;
        }
        break;
      case WebSocketOpcode::kContinuation:
        if (!c.fragmented) {
          Fail(c, ctx, kCloseProtocolError, "a continuation frame outside a fragmented message");
        } else {
          c.fragmented = !f.fin;
        }
        break;
      case WebSocketOpcode::kPing:
        if (!c.close_sent && c.control.size() - c.control_sent < kMaxPendingControlBytes) {
          AppendControl(c, WebSocketOpcode::kPong, payload, length);
        }
        break;
      case WebSocketOpcode::kPong:
        break;
      case WebSocketOpcode::kClose:
        PeerClose(c, ctx, payload, length);
        break;
    }
  }
  if (c.state == Connection::State::kFree) return;
  if (c.close_after_control) {
    c.in_size = 0;
    return;
  }
  std::memmove(c.in.data(), c.in.data() + pos, c.in_size - pos);
  c.in_size -= pos;
}

void PeerClose(Connection& c, ServerContext& ctx, const std::uint8_t* payload, std::size_t length) {
  if (c.close_sent) {  // the answer to our Close: the handshake is complete
    c.close_after_control = true;
    return;
  }
  if (length == 1) {
    Fail(c, ctx, kCloseProtocolError, "a Close frame with a 1-byte payload");
    return;
  }
  if (length >= 2) {
    const std::uint16_t code = static_cast<std::uint16_t>((payload[0] << 8) | payload[1]);
    if (!IsValidCloseCode(code)) {
      Fail(c, ctx, kCloseProtocolError, "close code " + std::to_string(code) + " is not one a peer may send");
      return;
    }
    AppendClose(c, code, "");
  } else {
    std::uint8_t header[kMaxServerHeaderBytes];
    const std::size_t h = EncodeServerFrameHeader(WebSocketOpcode::kClose, 0, header);
    c.control.append(reinterpret_cast<const char*>(header), h);
    c.close_sent = true;
  }
  c.close_after_control = true;
  c.deadline = NowSeconds() + ctx.params->close_timeout_s;
}

void Fail(Connection& c, ServerContext& ctx, std::uint16_t code, const std::string& why) {
  ctx.protocol_errors.fetch_add(1, std::memory_order_relaxed);
  if (!c.close_sent) AppendClose(c, code, why.substr(0, 123));
  c.close_after_control = true;
  c.deadline = NowSeconds() + ctx.params->close_timeout_s;
}

void AppendControl(Connection& c, WebSocketOpcode opcode, const std::uint8_t* payload, std::size_t length) {
  std::uint8_t header[kMaxServerHeaderBytes];
  const std::size_t h = EncodeServerFrameHeader(opcode, length, header);
  c.control.append(reinterpret_cast<const char*>(header), h);
  c.control.append(reinterpret_cast<const char*>(payload), length);
}

SendResult SendMessage(Connection& c, ServerContext& ctx) {
  const std::size_t total = c.header_bytes + c.message.size[0] + c.message.size[1];
  iovec iov[3];
  int count = 0;
  std::size_t skip = c.sent;
  const std::uint8_t* parts[3] = {c.header, c.message.data[0], c.message.data[1]};
  const std::size_t sizes[3] = {c.header_bytes, c.message.size[0], c.message.size[1]};
  for (int i = 0; i < 3; ++i) {
    if (skip >= sizes[i]) {
      skip -= sizes[i];
      continue;
    }
    iov[count].iov_base = const_cast<std::uint8_t*>(parts[i] + skip);
    iov[count].iov_len = sizes[i] - skip;
    skip = 0;
    ++count;
  }
  msghdr m{};
  m.msg_iov = iov;
  m.msg_iovlen = static_cast<std::size_t>(count);
  const ssize_t n = ::sendmsg(c.fd, &m, MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return SendResult::kBlocked;
    CloseConnection(c, ctx);
    return SendResult::kGone;
  }
  c.sent += static_cast<std::size_t>(n);
  if (c.sent < total) return SendResult::kBlocked;
  c.in_flight = false;
  ctx.source->Pop(c.id);
  ctx.messages_sent.fetch_add(1, std::memory_order_relaxed);
  return SendResult::kDone;
}

SendResult SendControl(Connection& c, ServerContext& ctx) {
  const ssize_t n = ::send(c.fd, c.control.data() + c.control_sent, c.control.size() - c.control_sent,
                           MSG_NOSIGNAL | MSG_DONTWAIT);
  if (n < 0) {
    if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return SendResult::kBlocked;
    CloseConnection(c, ctx);
    return SendResult::kGone;
  }
  c.control_sent += static_cast<std::size_t>(n);
  if (c.control_sent < c.control.size()) return SendResult::kBlocked;
  c.control.clear();  // keeps its capacity
  c.control_sent = 0;
  return SendResult::kDone;
}

}  // namespace

double NowSeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void Read(Connection& c, ServerContext& ctx) {
  for (int r = 0; r < kMaxReadsPerPoll && c.in_size < c.in.size(); ++r) {
    const ssize_t n = ::recv(c.fd, c.in.data() + c.in_size, c.in.size() - c.in_size, MSG_DONTWAIT);
    if (n == 0) {
      CloseConnection(c, ctx);  // the peer closed its side
      return;
    }
    if (n < 0) {
      if (errno == EINTR) continue;
      if (errno != EAGAIN && errno != EWOULDBLOCK) CloseConnection(c, ctx);
      return;
    }
    if (c.state == Connection::State::kRejecting || c.close_after_control) continue;  // discarded
    c.in_size += static_cast<std::size_t>(n);
    if (c.state == Connection::State::kHandshake) {
      Handshake(c, ctx);
    } else {
      Frames(c, ctx);
    }
    if (c.state == Connection::State::kFree) return;
  }
}

void AppendClose(Connection& c, std::uint16_t code, const std::string& reason) {
  std::uint8_t body[125];
  body[0] = static_cast<std::uint8_t>(code >> 8);
  body[1] = static_cast<std::uint8_t>(code);
  const std::size_t r = std::min<std::size_t>(reason.size(), 123);
  std::memcpy(body + 2, reason.data(), r);
  AppendControl(c, WebSocketOpcode::kClose, body, 2 + r);
  c.close_sent = true;
}

void Flush(Connection& c, ServerContext& ctx) {
  for (int k = 0; k < kMaxMessagesPerFlush; ++k) {
    if (c.in_flight) {
      if (SendMessage(c, ctx) != SendResult::kDone) return;
      continue;
    }
    if (c.control_sent < c.control.size()) {
      if (SendControl(c, ctx) != SendResult::kDone) return;
      continue;
    }
    if (c.close_after_control) {
      CloseConnection(c, ctx);
      return;
    }
    if (c.state != Connection::State::kOpen || c.close_sent) return;
    if (!ctx.source->Front(c.id, &c.message)) return;
    c.header_bytes = EncodeServerFrameHeader(c.message.opcode, c.message.size[0] + c.message.size[1], c.header);
    c.sent = 0;
    c.in_flight = true;
  }
}

void CloseConnection(Connection& c, ServerContext& ctx) {
  if (c.opened) {
    ctx.source->OnClose(c.id);
    ctx.clients_open.fetch_sub(1);
  }
  // Unread input makes close() send a reset, which can overtake our last bytes: drain it.
  std::uint8_t scratch[4096];
  for (int i = 0; i < 4 && ::recv(c.fd, scratch, sizeof(scratch), MSG_DONTWAIT) > 0; ++i) {
  }
  ::close(c.fd);
  c.state = Connection::State::kFree;
  c.fd = -1;
  c.deadline = 0;
  c.in_size = 0;
  c.control.clear();
  c.control_sent = 0;
  c.close_after_control = c.opened = c.close_sent = c.fragmented = c.in_flight = false;
}

}  // namespace spinner::viewer::internal
