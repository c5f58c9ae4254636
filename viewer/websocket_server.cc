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
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <thread>
#include <vector>

#include "spinner/viewer/websocket_connection.h"
#include "spinner/viewer/websocket_handshake.h"

namespace spinner::viewer {
namespace {

constexpr int kMaxAcceptsPerPoll = 16;
constexpr int kIdlePollMs = 50;

[[noreturn]] void Invalid(const char* field, const std::string& why, const std::string& value) {
  throw std::invalid_argument("WebSocketServerParams: " + std::string(field) + " " + why + ", got '" + value + "'");
}

bool FinitePositive(double x) { return std::isfinite(x) && x > 0; }

using internal::Connection;
using State = Connection::State;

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
  Impl(const WebSocketServerParams& params, MessageSource* source) : p_(params) {
    p_.Validate();
    if (source == nullptr) throw std::invalid_argument("WebSocketServer: source is null");
    ctx_.params = &p_;
    ctx_.source = source;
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
    const std::size_t in_capacity = std::max(internal::kMaxHeadBytes, p_.max_client_payload_bytes + 14);
    for (std::size_t i = 0; i < conns_.size(); ++i) {
      conns_[i].id = static_cast<int>(i);
      conns_[i].in.resize(in_capacity);
      conns_[i].control.reserve(internal::kMaxPendingControlBytes + 256);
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
  internal::ServerContext ctx_;

 private:
  void Loop() {
    bool stopping = false;
    double stop_deadline = 0;
    for (;;) {
      if (!stopping && stop_.load()) {
        stopping = true;
        stop_deadline = internal::NowSeconds() + p_.close_timeout_s;
        for (Connection& c : conns_) {
          if (c.state == State::kOpen) {
            internal::AppendClose(c, kCloseGoingAway, "server stopping");
            c.state = State::kClosing;
            c.deadline = stop_deadline;
          } else if (c.state == State::kHandshake || c.state == State::kRejecting) {
            internal::CloseConnection(c, ctx_);
          }
        }
      }
      if (stopping && (internal::NowSeconds() > stop_deadline ||
                       std::all_of(conns_.begin(), conns_.end(),
                                   [](const Connection& c) { return c.state == State::kFree; }))) {
        break;
      }
      std::size_t n = 0;
      fds_[n++] = {wake_fd_, POLLIN, 0};
      const std::size_t listen_slot = stopping ? fds_.size() : n;
      if (!stopping) fds_[n++] = {listen_fd_, POLLIN, 0};
      bool any_open = false;
      for (std::size_t i = 0; i < conns_.size(); ++i) {
        Connection& c = conns_[i];
        if (c.state == State::kFree) continue;
        short events = POLLIN;
        if (c.wants_write()) events |= POLLOUT;
        fds_[n] = {c.fd, events, 0};
        slot_[n++] = i;
        any_open = any_open || c.state == State::kOpen;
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
          if (c.fd == fds_[k].fd && c.state != State::kFree) internal::Read(c, ctx_);
        }
      }
      const double now = internal::NowSeconds();
      for (Connection& c : conns_) {
        if (c.state == State::kFree) continue;
        internal::Flush(c, ctx_);
        if (c.state != State::kFree && c.deadline > 0 && now > c.deadline) internal::CloseConnection(c, ctx_);
      }
    }
    for (Connection& c : conns_) {
      if (c.state != State::kFree) internal::CloseConnection(c, ctx_);
    }
  }

  void Accept() {
    for (int k = 0; k < kMaxAcceptsPerPoll; ++k) {
      const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
      if (fd < 0) return;  // EAGAIN, or a transient error (EMFILE, ECONNABORTED): the next poll
      ctx_.accepted.fetch_add(1, std::memory_order_relaxed);
      auto free = std::find_if(conns_.begin(), conns_.end(),
                               [](const Connection& c) { return c.state == State::kFree; });
      if (free == conns_.end()) {
        const std::string r = ErrorResponse(503, "the live stream serves at most " + std::to_string(p_.max_clients) +
                                                     " clients at once");
        [[maybe_unused]] const ssize_t s = ::send(fd, r.data(), r.size(), MSG_NOSIGNAL | MSG_DONTWAIT);
        ::close(fd);
        ctx_.rejected.fetch_add(1, std::memory_order_relaxed);
        continue;
      }
      const int one = 1;
      ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
      if (p_.send_buffer_bytes > 0) {
        ::setsockopt(fd, SOL_SOCKET, SO_SNDBUF, &p_.send_buffer_bytes, sizeof(p_.send_buffer_bytes));
      }
      Connection& c = *free;
      c.state = State::kHandshake;
      c.fd = fd;
      c.deadline = internal::NowSeconds() + p_.handshake_timeout_s;
    }
  }

  std::vector<Connection> conns_;
  int listen_fd_ = -1;
  int wake_fd_ = -1;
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
int WebSocketServer::clients_open() const { return impl_->ctx_.clients_open.load(); }
std::uint64_t WebSocketServer::connections_accepted() const { return impl_->ctx_.accepted.load(); }
std::uint64_t WebSocketServer::handshakes_rejected() const { return impl_->ctx_.rejected.load(); }
std::uint64_t WebSocketServer::messages_sent() const { return impl_->ctx_.messages_sent.load(); }
std::uint64_t WebSocketServer::protocol_errors() const { return impl_->ctx_.protocol_errors.load(); }

}  // namespace spinner::viewer
