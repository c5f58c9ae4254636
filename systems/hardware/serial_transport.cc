#include "spinner/systems/hardware/serial_transport.h"

#include <fcntl.h>
#include <termios.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>
#include <string>

namespace spinner::systems::hardware {
namespace {

struct BaudEntry {
  int baud;
  speed_t speed;
};

// The rates termios has constants for (Linux; the high ones where the headers define them).
constexpr BaudEntry kBauds[] = {
    {9600, B9600},     {19200, B19200},   {38400, B38400},   {57600, B57600},   {115200, B115200},
    {230400, B230400},
#ifdef B460800
    {460800, B460800},
#endif
#ifdef B500000
    {500000, B500000},
#endif
#ifdef B576000
    {576000, B576000},
#endif
#ifdef B921600
    {921600, B921600},
#endif
#ifdef B1000000
    {1000000, B1000000},
#endif
#ifdef B1152000
    {1152000, B1152000},
#endif
#ifdef B1500000
    {1500000, B1500000},
#endif
#ifdef B2000000
    {2000000, B2000000},
#endif
#ifdef B2500000
    {2500000, B2500000},
#endif
#ifdef B3000000
    {3000000, B3000000},
#endif
#ifdef B3500000
    {3500000, B3500000},
#endif
#ifdef B4000000
    {4000000, B4000000},
#endif
};

std::string ErrnoText(int error) { return std::strerror(error); }

}  // namespace

std::string SerialTransport::SupportedBaudRates() {
  std::string s;
  for (const BaudEntry& b : kBauds) {
    if (!s.empty()) s += ", ";
    s += std::to_string(b.baud);
  }
  return s;
}

SerialTransport::SerialTransport(const SerialTransportParams& params) : params_(params) {
  const std::string& dev = params_.device;
  if (dev.empty()) throw std::invalid_argument("SerialTransport: parameter device must not be empty");
  const BaudEntry* entry = nullptr;
  for (const BaudEntry& b : kBauds) {
    if (b.baud == params_.baud) entry = &b;
  }
  if (entry == nullptr) {
    throw std::invalid_argument("SerialTransport: parameter baud must be one of " + SupportedBaudRates() +
                                ", got " + std::to_string(params_.baud) + " (device " + dev + ")");
  }
  fd_ = ::open(dev.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd_ < 0) throw std::runtime_error("SerialTransport: cannot open " + dev + ": " + ErrnoText(errno));
  auto fail = [&](const std::string& what) {
    const int error = errno;
    ::close(fd_);
    fd_ = -1;
    throw std::runtime_error("SerialTransport: " + dev + ": " + what + ": " + ErrnoText(error));
  };
  termios tio{};
  if (::tcgetattr(fd_, &tio) != 0) fail("not a terminal (tcgetattr)");
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CSTOPB);
  if (params_.hardware_flow_control) {
    tio.c_cflag |= CRTSCTS;
  } else {
    tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS);
  }
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  if (::cfsetispeed(&tio, entry->speed) != 0 || ::cfsetospeed(&tio, entry->speed) != 0) {
    fail("cannot set " + std::to_string(params_.baud) + " baud");
  }
  if (::tcsetattr(fd_, TCSANOW, &tio) != 0) fail("tcsetattr");
  if (::tcflush(fd_, TCIOFLUSH) != 0) fail("tcflush");
}

SerialTransport::~SerialTransport() {
  if (fd_ >= 0) ::close(fd_);
}

std::size_t SerialTransport::WriteSome(const std::uint8_t* data, std::size_t size) {
  std::size_t done = 0;
  while (done < size) {
    const ssize_t n = ::write(fd_, data + done, size - done);
    if (n > 0) {
      done += static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n == 0 || errno == EAGAIN || errno == EWOULDBLOCK) break;  // the kernel's buffer is full
    throw std::runtime_error("SerialTransport: write to " + params_.device + " failed: " + ErrnoText(errno));
  }
  bytes_sent_ += done;
  return done;
}

bool SerialTransport::Flush() {
  if (pending_size_ == 0) return true;
  const std::size_t n = WriteSome(pending_.data() + pending_begin_, pending_size_);
  pending_begin_ += n;
  pending_size_ -= n;
  if (pending_size_ == 0) pending_begin_ = 0;
  return pending_size_ == 0;
}

bool SerialTransport::Send(const std::uint8_t* data, std::size_t size) {
  if (!Flush()) {
    ++send_dropped_;
    return false;
  }
  if (size == 0) return true;
  const std::size_t n = WriteSome(data, size);
  if (n == size) return true;
  if (n == 0) {
    ++send_dropped_;
    return false;
  }
  ++partial_writes_;
  const std::size_t rest = size - n;
  if (rest > kPendingCapacity) {
    ++torn_;
    return false;
  }
  std::memcpy(pending_.data(), data + n, rest);
  pending_begin_ = 0;
  pending_size_ = rest;
  return true;
}

std::size_t SerialTransport::Receive(std::uint8_t* buffer, std::size_t capacity) {
  Flush();
  if (capacity == 0) return 0;
  for (;;) {
    const ssize_t n = ::read(fd_, buffer, capacity);
    if (n > 0) {
      bytes_received_ += static_cast<std::uint64_t>(n);
      return static_cast<std::size_t>(n);
    }
    if (n == 0) return 0;
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) return 0;
    throw std::runtime_error("SerialTransport: read from " + params_.device + " failed: " + ErrnoText(errno));
  }
}

}  // namespace spinner::systems::hardware
