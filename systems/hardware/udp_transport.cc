#include "spinner/systems/hardware/udp_transport.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace spinner::systems::hardware {
namespace {

[[noreturn]] void Invalid(const char* name, const std::string& why, const std::string& value) {
  throw std::invalid_argument("UdpTransport: parameter " + std::string(name) + " " + why + ", got '" +
                              value + "'");
}

std::string Endpoint(const std::string& address, int port) {
  return address.find(':') != std::string::npos ? "[" + address + "]:" + std::to_string(port)
                                                : address + ":" + std::to_string(port);
}

// Fills `out` for a numeric IPv4 or IPv6 address; returns the family (0 if neither).
int ParseAddress(const std::string& address, int port, sockaddr_storage* out, socklen_t* length) {
  std::memset(out, 0, sizeof(*out));
  sockaddr_in v4{};
  if (inet_pton(AF_INET, address.c_str(), &v4.sin_addr) == 1) {
    v4.sin_family = AF_INET;
    v4.sin_port = htons(static_cast<std::uint16_t>(port));
    std::memcpy(out, &v4, sizeof(v4));
    *length = sizeof(v4);
    return AF_INET;
  }
  sockaddr_in6 v6{};
  if (inet_pton(AF_INET6, address.c_str(), &v6.sin6_addr) == 1) {
    v6.sin6_family = AF_INET6;
    v6.sin6_port = htons(static_cast<std::uint16_t>(port));
    std::memcpy(out, &v6, sizeof(v6));
    *length = sizeof(v6);
    return AF_INET6;
  }
  return 0;
}

}  // namespace

UdpTransport::UdpTransport(const UdpTransportParams& params) : params_(params) {
  const UdpTransportParams& p = params_;
  if (p.bind_port < 0 || p.bind_port > 65535) Invalid("bind_port", "must be in 0..65535", std::to_string(p.bind_port));
  sockaddr_storage local{};
  socklen_t local_length = 0;
  family_ = ParseAddress(p.bind_address, p.bind_port, &local, &local_length);
  if (family_ == 0) Invalid("bind_address", "must be a numeric IPv4 or IPv6 address", p.bind_address);
  if (!p.remote_address.empty()) {
    SetRemote(p.remote_address, p.remote_port);
  } else if (p.remote_port != 0) {
    Invalid("remote_port", "needs a remote_address (leave it 0 to reply to the last sender)",
            std::to_string(p.remote_port));
  }

  if (p.receive_buffer_bytes < 0 || p.receive_buffer_bytes > (1 << 30)) {
    Invalid("receive_buffer_bytes", "must be in 0..1073741824 (0: the system's default)",
            std::to_string(p.receive_buffer_bytes));
  }

  fd_ = ::socket(family_, SOCK_DGRAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd_ < 0) {
    throw std::runtime_error("UdpTransport: socket() for " + Endpoint(p.bind_address, p.bind_port) +
                             " failed: " + std::strerror(errno));
  }
  if (p.receive_buffer_bytes > 0) {
    // Forced past rmem_max where permitted, else asked for (and capped by the kernel).
    const int bytes = p.receive_buffer_bytes;
    if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof(bytes)) != 0 &&
        ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes)) != 0) {
      const int error = errno;
      ::close(fd_);
      fd_ = -1;
      throw std::runtime_error("UdpTransport: cannot set the receive buffer of " +
                               Endpoint(p.bind_address, p.bind_port) + " to " + std::to_string(bytes) +
                               " bytes: " + std::strerror(error));
    }
  }
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&local), local_length) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("UdpTransport: cannot bind " + Endpoint(p.bind_address, p.bind_port) + ": " +
                             std::strerror(error));
  }
  sockaddr_storage bound{};
  socklen_t bound_length = sizeof(bound);
  if (::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &bound_length) != 0) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("UdpTransport: getsockname for " + Endpoint(p.bind_address, p.bind_port) +
                             " failed: " + std::strerror(error));
  }
  if (bound.ss_family == AF_INET) {
    sockaddr_in v4{};
    std::memcpy(&v4, &bound, sizeof(v4));
    local_port_ = ntohs(v4.sin_port);
  } else {
    sockaddr_in6 v6{};
    std::memcpy(&v6, &bound, sizeof(v6));
    local_port_ = ntohs(v6.sin6_port);
  }
}

UdpTransport::~UdpTransport() {
  if (fd_ >= 0) ::close(fd_);
}

void UdpTransport::SetRemote(const std::string& address, int port) {
  if (port < 1 || port > 65535) Invalid("remote_port", "must be in 1..65535", std::to_string(port));
  sockaddr_storage remote{};
  socklen_t length = 0;
  const int family = ParseAddress(address, port, &remote, &length);
  if (family == 0) Invalid("remote_address", "must be a numeric IPv4 or IPv6 address", address);
  if (family != family_) {
    Invalid("remote_address", "must be of the bind_address's family (" + params_.bind_address + ")", address);
  }
  params_.remote_address = address;
  params_.remote_port = port;
  remote_ = remote;
  remote_length_ = length;
  fixed_remote_ = true;
  has_remote_ = true;
}

std::string UdpTransport::Where() const {
  std::string where = Endpoint(params_.bind_address, local_port_);
  if (fixed_remote_ && !params_.remote_address.empty()) {
    where += " -> " + Endpoint(params_.remote_address, params_.remote_port);
  }
  return where;
}

bool UdpTransport::FromRemote(const sockaddr_storage& from) const {
  if (from.ss_family != remote_.ss_family) return false;
  if (from.ss_family == AF_INET) {
    sockaddr_in a{}, b{};
    std::memcpy(&a, &from, sizeof(a));
    std::memcpy(&b, &remote_, sizeof(b));
    return a.sin_port == b.sin_port && a.sin_addr.s_addr == b.sin_addr.s_addr;
  }
  sockaddr_in6 a{}, b{};
  std::memcpy(&a, &from, sizeof(a));
  std::memcpy(&b, &remote_, sizeof(b));
  return a.sin6_port == b.sin6_port && std::memcmp(&a.sin6_addr, &b.sin6_addr, sizeof(a.sin6_addr)) == 0;
}

bool UdpTransport::Send(const std::uint8_t* data, std::size_t size) {
  if (!has_remote_) {
    ++send_dropped_;
    return false;
  }
  const ssize_t n = ::sendto(fd_, data, size, MSG_DONTWAIT | MSG_NOSIGNAL,
                             reinterpret_cast<const sockaddr*>(&remote_), remote_length_);
  if (n < 0) {
    const int error = errno;
    // Full buffers, or an earlier datagram's ICMP "port unreachable" surfacing here: the
    // peer is not listening (yet); that is a dropped datagram, not a broken socket.
    if (error == EAGAIN || error == EWOULDBLOCK || error == ENOBUFS || error == ECONNREFUSED ||
        error == EINTR) {
      ++send_dropped_;
      return false;
    }
    throw std::runtime_error("UdpTransport: sendto on " + Where() + " failed: " + std::strerror(error));
  }
  ++sent_;
  return true;
}

std::size_t UdpTransport::Receive(std::uint8_t* buffer, std::size_t capacity) {
  for (int foreign = 0; foreign < kMaxForeignPerReceive;) {
    sockaddr_storage from{};
    socklen_t from_length = sizeof(from);
    const ssize_t n = ::recvfrom(fd_, buffer, capacity, MSG_DONTWAIT | MSG_TRUNC,
                                 reinterpret_cast<sockaddr*>(&from), &from_length);
    if (n < 0) {
      const int error = errno;
      if (error == EAGAIN || error == EWOULDBLOCK) return 0;
      if (error == EINTR || error == ECONNREFUSED) continue;  // retry / stale ICMP error
      throw std::runtime_error("UdpTransport: recvfrom on " + Where() + " failed: " + std::strerror(error));
    }
    if (fixed_remote_ && !FromRemote(from)) {
      ++foreign_, ++foreign;
      continue;
    }
    ++received_;
    if (!fixed_remote_) {
      remote_ = from;
      remote_length_ = from_length;
      has_remote_ = true;
      fixed_remote_ = params_.lock_to_first_sender;
    }
    const std::size_t length = static_cast<std::size_t>(n);
    if (length > capacity) {
      ++truncated_;
      return capacity;
    }
    return length;
  }
  return 0;  // a flood from elsewhere: what is left waits for the next call
}

int UdpTransport::receive_buffer_bytes() const {
  int bytes = 0;
  socklen_t length = sizeof(bytes);
  if (::getsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, &length) != 0) return -1;
  return bytes;
}

}  // namespace spinner::systems::hardware
