#include "spinner/viewer/websocket_server.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/eventfd.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string_view>
#include <thread>
#include <vector>

#include "spinner/viewer/websocket_handshake.h"

namespace spinner::viewer {
namespace {

constexpr std::size_t kMaxHeadBytes = 8192;
constexpr int kMaxMessagesPerFlush = 256;
constexpr int kMaxAcceptsPerPoll = 16;
constexpr int kMaxReadsPerPoll = 8;
constexpr std::size_t kMaxPendingControlBytes = 4096;  // beyond it, Pings go unanswered
constexpr int kIdlePollMs = 50;

[[noreturn]] void Invalid(const char* field, const std::string& why, const std::string& value) {
  throw std::invalid_argument("WebSocketServerParams: " + std::string(field) + " " + why + ", got '" + value + "'");
}

bool FinitePositive(double x) { return std::isfinite(x) && x > 0; }

double Now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Connection {
  enum class State { kFree, kHandshake, kOpen, kClosing, kRejecting };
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
};

enum class SendResult { kDone, kBlocked, kGone };

}  // namespace

void WebSocketServerParams::Validate() const {
  in_addr a{};
  if (inet_pton(AF_INET, address.c_str(), &a) != 1 || (ntohl(a.s_addr) >> 24) != 127) {
    Invalid("address", "must be a numeric IPv4 loopback address (127.x.y.z)", address);
  }
  if (port < 0 || port > 65535) Invalid("port", "must be in 0..65535 (0: ephemeral)", std::to_string(port));
  if (path.empty() || path[0] != '/' || path.find_first_of(" \t\r\n?#") != std::string::npos) {
    Invalid("path", "must start with '/' and hold no whitespace, '?' or '#'", path);
  }
  if (max_clients < 1 || max_clients > 64) Invalid("max_clients", "must be in 1..64", std::to_string(max_clients));
  if (!FinitePositive(poll_period_s) || poll_period_s > 1.0) {
    Invalid("poll_period_s", "must be in (0, 1] s", std::to_string(poll_period_s));
  }
  if (!FinitePositive(handshake_timeout_s)) {
    Invalid("handshake_timeout_s", "must be a positive number of seconds", std::to_string(handshake_timeout_s));
  }
  if (!FinitePositive(close_timeout_s)) {
    Invalid("close_timeout_s", "must be a positive number of seconds", std::to_string(close_timeout_s));
  }
  if (max_client_payload_bytes < 125 || max_client_payload_bytes > (1u << 20)) {
    Invalid("max_client_payload_bytes", "must be in 125..1048576 (a control frame carries up to 125)",
            std::to_string(max_client_payload_bytes));
  }
  if (send_buffer_bytes < 0) Invalid("send_buffer_bytes", "must be >= 0 (0: the system's default)",
                                     std::to_string(send_buffer_bytes));
}

class WebSocketServer::Impl {
 public:
  Impl(const WebSocketServerParams& params, MessageSource* source) : p_(params), source_(source) {
    p_.Validate();
    if (source == nullptr) throw std::invalid_argument("WebSocketServer: source is null");
    const std::string where = p_.address + ":" + std::to_string(p_.port);
    listen_fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (listen_fd_ < 0) throw std::runtime_error("WebSocketServer: socket() for " + where + " failed: " + std::strerror(errno));
    const int one = 1;
    ::setsockopt(listen_fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof(one));  // restart over TIME_WAIT
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(p_.port));
    inet_pton(AF_INET, p_.address.c_str(), &a.sin_addr);
    if (::bind(listen_fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0 || ::listen(listen_fd_, 16) != 0) {
      const int error = errno;
      ::close(listen_fd_);
      throw std::runtime_error("WebSocketServer: cannot listen on " + where + ": " + std::strerror(error) +
                               (error == EADDRINUSE ? " (another program holds the port; choose another, or 0)" : ""));
    }
    sockaddr_in bound{};
    socklen_t length = sizeof(bound);
    ::getsockname(listen_fd_, reinterpret_cast<sockaddr*>(&bound), &length);
    port_ = ntohs(bound.sin_port);
    wake_fd_ = ::eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
    if (wake_fd_ < 0) {
      const int error = errno;
      ::close(listen_fd_);
      throw std::runtime_error("WebSocketServer: eventfd failed: " + std::string(std::strerror(error)));
    }
    conns_.resize(static_cast<std::size_t>(p_.max_clients));
    const std::size_t in_capacity = std::max(kMaxHeadBytes, p_.max_client_payload_bytes + 14);
    for (Connection& c : conns_) {
      c.in.resize(in_capacity);
      c.control.reserve(kMaxPendingControlBytes + 256);
    }
    fds_.resize(conns_.size() + 2);
    slot_.resize(fds_.size());
    thread_ = std::thread([this] { Loop(); });
  }

  ~Impl() {
    stop_.store(true);
    Wake();
    thread_.join();
    ::close(wake_fd_);
    ::close(listen_fd_);
  }

  void Wake() {
    const std::uint64_t one = 1;
    [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof(one));
  }

  const WebSocketServerParams p_;
  int port_ = 0;
  std::atomic<int> clients_open_{0};
  std::atomic<std::uint64_t> accepted_{0}, rejected_{0}, messages_sent_{0}, protocol_errors_{0};

 private:
  void Loop() {
    bool stopping = false;
    double stop_deadline = 0;
    for (;;) {
      if (!stopping && stop_.load()) {
        stopping = true;
        stop_deadline = Now() + p_.close_timeout_s;
        for (Connection& c : conns_) {
          if (c.state == Connection::State::kOpen) {
            AppendClose(c, kCloseGoingAway, "server stopping");
            c.state = Connection::State::kClosing;
            c.deadline = stop_deadline;
          } else if (c.state == Connection::State::kHandshake || c.state == Connection::State::kRejecting) {
            CloseConnection(c);
          }
        }
      }
      if (stopping && (Now() > stop_deadline ||
                       std::all_of(conns_.begin(), conns_.end(),
                                   [](const Connection& c) { return c.state == Connection::State::kFree; }))) {
        break;
      }
      std::size_t n = 0;
      fds_[n++] = {wake_fd_, POLLIN, 0};
      const std::size_t listen_slot = stopping ? fds_.size() : n;
      if (!stopping) fds_[n++] = {listen_fd_, POLLIN, 0};
      bool any_open = false;
      for (std::size_t i = 0; i < conns_.size(); ++i) {
        Connection& c = conns_[i];
        if (c.state == Connection::State::kFree) continue;
        short events = POLLIN;
        if (c.in_flight || c.control_sent < c.control.size()) events |= POLLOUT;
        fds_[n] = {c.fd, events, 0};
        slot_[n++] = i;
        any_open = any_open || c.state == Connection::State::kOpen;
      }
      const int timeout_ms = any_open ? std::max(1, static_cast<int>(std::lround(p_.poll_period_s * 1e3))) : kIdlePollMs;
      if (::poll(fds_.data(), n, timeout_ms) > 0) {
        if (fds_[0].revents & POLLIN) {
          std::uint64_t count = 0;
          [[maybe_unused]] const ssize_t r = ::read(wake_fd_, &count, sizeof(count));
        }
        if (listen_slot < n && (fds_[listen_slot].revents & POLLIN)) Accept();
        for (std::size_t k = 0; k < n; ++k) {
          if (k == 0 || k == listen_slot || fds_[k].revents == 0) continue;
          Connection& c = conns_[slot_[k]];
          if (c.fd == fds_[k].fd && c.state != Connection::State::kFree) Read(c);
        }
      }
      const double now = Now();
      for (Connection& c : conns_) {
        if (c.state == Connection::State::kFree) continue;
        Flush(c);
        if (c.state != Connection::State::kFree && c.deadline > 0 && now > c.deadline) CloseConnection(c);
      }
    }
    for (Connection& c : conns_) {
      if (c.state != Connection::State::kFree) CloseConnection(c);
    }
  }

  int Id(const Connection& c) const { return static_cast<int>(&c - conns_.data()); }

  void Accept() {
    for (int k = 0; k < kMaxAcceptsPerPoll; ++k) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) return;  // EAGAIN, or a transient error (EMFILE, ECONNABORTED): the next poll
      accepted_.fetch_add(1, std::memory_order_relaxed);
      auto free = std::find_if(conns_.begin(), conns_.end(),
                               [](const Connection& c) { return c.state == Connection::State::kFree; });
      if (free == conns_.end()) {
        const std::string r = ErrorResponse(503, "the live stream serves at most " + std::to_string(p_.max_clients) +
                                                     " clients at once");
        [[maybe_unused]] const ssize_t s = ::send(fd, r.data(), r.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        ::close(fd);
        rejected_.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
      if (p_.send_buffer_bytes > 0) {
        ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &p_.send_buffer_bytes, sizeof(p_.send_buffer_bytes));
      }
      Connection& c = *free;
      c.state = Connection::State::kHandshake;
      c.fd = fd;
      c.deadline = Now() + p_.handshake_timeout_s;
    }
  }

  void Read(Connection& c) {
    for (int r = 0; r < kMaxReadsPerPoll && c.in_size < c.in.size(); ++r) {
      const ssize_t n = ::recv(c.fd, c.in.data() + c.in_size, c.in.size() - c.in_size, MSG_DONTWAIT);
      if (n == 0) {
        CloseConnection(c);  // the peer closed its side
        return;
      }
      if (n < 0) {
        if (errno == EINTR) continue;
        if (errno != EAGAIN && errno != EWOULDBLOCK) CloseConnection(c);
        return;
      }
      if (c.state == Connection::State::kRejecting || c.close_after_control) continue;  // discarded
      c.in_size += static_cast<std::size_t>(n);
      if (c.state == Connection::State::kHandshake) {
        Handshake(c);
      } else {
        Frames(c);
      }
      if (c.state == Connection::State::kFree) return;
    }
  }

  void Handshake(Connection& c) {
    const std::string_view got(reinterpret_cast<const char*>(c.in.data()), c.in_size);
    const std::size_t end = got.find("\r\n\r\n");
    if (end == std::string_view::npos) {
      if (c.in_size >= kMaxHeadBytes) {
        Reject(c, 431, "the request head exceeds " + std::to_string(kMaxHeadBytes) + " bytes");
      }
      return;
    }
    const UpgradeDecision d = ParseUpgradeRequest(got.substr(0, end + 4), p_.path);
    if (d.status != 101) {
      Reject(c, d.status, d.reason);
      return;
    }
    const std::size_t rest = c.in_size - (end + 4);
    std::memmove(c.in.data(), c.in.data() + end + 4, rest);
    c.in_size = rest;
    c.control += AcceptResponse(d.key);
    c.state = Connection::State::kOpen;
    c.deadline = 0;
    c.opened = true;
    clients_open_.fetch_add(1);
    source_->OnOpen(Id(c));
    if (c.in_size > 0) Frames(c);  // frames that came with the head
  }

  void Reject(Connection& c, int status, const std::string& reason) {
    c.control = ErrorResponse(status, reason);
    c.control_sent = 0;
    c.state = Connection::State::kRejecting;
    c.close_after_control = true;
    c.in_size = 0;
    c.deadline = Now() + p_.close_timeout_s;
    rejected_.fetch_add(1, std::memory_order_relaxed);
  }

  void Frames(Connection& c) {
    std::size_t pos = 0;
    while (c.state != Connection::State::kFree && !c.close_after_control) {
      const ClientFrame f = ParseClientFrame(c.in.data() + pos, c.in_size - pos, p_.max_client_payload_bytes);
      if (f.result == ClientFrame::Result::kIncomplete) break;
      if (f.result == ClientFrame::Result::kError) {
        Fail(c, f.close_code, f.error);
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
            Fail(c, kCloseProtocolError, "a new data message began inside a fragmented one");
          } else {
            c.fragmented = !f.fin;
          }
          break;
        case WebSocketOpcode::kContinuation:
          if (!c.fragmented) {
            Fail(c, kCloseProtocolError, "a continuation frame outside a fragmented message");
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
          PeerClose(c, payload, length);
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

  void PeerClose(Connection& c, const std::uint8_t* payload, std::size_t length) {
    if (c.close_sent) {  // the answer to our Close: the handshake is complete
      c.close_after_control = true;
      return;
    }
    if (length == 1) {
      Fail(c, kCloseProtocolError, "a Close frame with a 1-byte payload");
      return;
    }
    if (length >= 2) {
      const std::uint16_t code = static_cast<std::uint16_t>((payload[0] << 8) | payload[1]);
      if (!IsValidCloseCode(code)) {
        Fail(c, kCloseProtocolError, "close code " + std::to_string(code) + " is not one a peer may send");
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
    c.deadline = Now() + p_.close_timeout_s;
  }

  void Fail(Connection& c, std::uint16_t code, const std::string& why) {
    protocol_errors_.fetch_add(1, std::memory_order_relaxed);
    if (!c.close_sent) AppendClose(c, code, why.substr(0, 123));
    c.close_after_control = true;
    c.deadline = Now() + p_.close_timeout_s;
  }

  void AppendControl(Connection& c, WebSocketOpcode opcode, const std::uint8_t* payload, std::size_t length) {
    std::uint8_t header[kMaxServerHeaderBytes];
    const std::size_t h = EncodeServerFrameHeader(opcode, length, header);
    c.control.append(reinterpret_cast<const char*>(header), h);
    c.control.append(reinterpret_cast<const char*>(payload), length);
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

  void Flush(Connection& c) {
    for (int k = 0; k < kMaxMessagesPerFlush; ++k) {
      if (c.in_flight) {
        if (SendMessage(c) != SendResult::kDone) return;
        continue;
      }
      if (c.control_sent < c.control.size()) {
        if (SendControl(c) != SendResult::kDone) return;
        continue;
      }
      if (c.close_after_control) {
        CloseConnection(c);
        return;
      }
      if (c.state != Connection::State::kOpen || c.close_sent) return;
      if (!source_->Front(Id(c), &c.message)) return;
      c.header_bytes = EncodeServerFrameHeader(c.message.opcode, c.message.size[0] + c.message.size[1], c.header);
      c.sent = 0;
      c.in_flight = true;
    }
  }

  SendResult SendMessage(Connection& c) {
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
      CloseConnection(c);
      return SendResult::kGone;
    }
    c.sent += static_cast<std::size_t>(n);
    if (c.sent < total) return SendResult::kBlocked;
    c.in_flight = false;
    source_->Pop(Id(c));
    messages_sent_.fetch_add(1, std::memory_order_relaxed);
    return SendResult::kDone;
  }

  SendResult SendControl(Connection& c) {
    const ssize_t n = ::send(c.fd, c.control.data() + c.control_sent, c.control.size() - c.control_sent,
                             MSG_NOSIGNAL | MSG_DONTWAIT);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK || errno == EINTR) return SendResult::kBlocked;
      CloseConnection(c);
      return SendResult::kGone;
    }
    c.control_sent += static_cast<std::size_t>(n);
    if (c.control_sent < c.control.size()) return SendResult::kBlocked;
    c.control.clear();  // keeps its capacity
    c.control_sent = 0;
    return SendResult::kDone;
  }

  void CloseConnection(Connection& c) {
    if (c.opened) {
      source_->OnClose(Id(c));
      clients_open_.fetch_sub(1);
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

  MessageSource* source_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;
  std::vector<Connection> conns_;
  std::vector<pollfd> fds_;
  std::vector<std::size_t> slot_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

WebSocketServer::WebSocketServer(const WebSocketServerParams& params, MessageSource* source)
    : impl_(std::make_unique<Impl>(params, source)) {}
WebSocketServer::~WebSocketServer() = default;

int WebSocketServer::port() const { return impl_->port_; }
std::string WebSocketServer::url() const {
  return "ws://" + impl_->p_.address + ":" + std::to_string(impl_->port_) + impl_->p_.path;
}
void WebSocketServer::Wake() { impl_->Wake(); }
int WebSocketServer::clients_open() const { return impl_->clients_open_.load(); }
std::uint64_t WebSocketServer::connections_accepted() const { return impl_->accepted_.load(); }
std::uint64_t WebSocketServer::handshakes_rejected() const { return impl_->rejected_.load(); }
std::uint64_t WebSocketServer::messages_sent() const { return impl_->messages_sent_.load(); }
std::uint64_t WebSocketServer::protocol_errors() const { return impl_->protocol_errors_.load(); }

}  // namespace spinner::viewer
