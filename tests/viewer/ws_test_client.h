#pragma once
/// @file
/// WsTestClient: a WebSocket client for the tests, written from RFC 6455 independently of
/// viewer/websocket_*: a blocking TCP socket to 127.0.0.1, its own request, its own frame
/// parser (which insists that server frames are unmasked) and its own masking of what it
/// sends. Every wait is bounded by a timeout; nothing here retries forever.

#include <arpa/inet.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <chrono>
#include <cstdint>
#include <cstring>
#include <optional>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

namespace spinner::viewer::testing {

/// RFC 6455 section 1.3's example key and the accept value it gives.
inline constexpr char kRfcKey[] = "dGhlIHNhbXBsZSBub25jZQ==";
inline constexpr char kRfcAccept[] = "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=";

class WsTestClient {
 public:
  struct Frame {
    bool fin = false;
    int opcode = -1;
    std::vector<std::uint8_t> payload;
    std::string text() const { return std::string(payload.begin(), payload.end()); }
  };

  explicit WsTestClient(int port) : rng_(static_cast<unsigned>(port) * 7919u) {
    fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
    if (fd_ < 0) throw std::runtime_error("WsTestClient: socket failed");
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_port = htons(static_cast<std::uint16_t>(port));
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    if (::connect(fd_, reinterpret_cast<const sockaddr*>(&a), sizeof(a)) != 0) {
      ::close(fd_);
      throw std::runtime_error("WsTestClient: connect to 127.0.0.1:" + std::to_string(port) + " failed: " +
                               std::strerror(errno));
    }
  }
  ~WsTestClient() { Close(); }
  WsTestClient(const WsTestClient&) = delete;
  WsTestClient& operator=(const WsTestClient&) = delete;

  void Close() {
    if (fd_ >= 0) ::close(fd_);
    fd_ = -1;
  }
  /// Sets a small receive buffer (before the handshake): a client that does not read fills
  /// its socket sooner.
  void SetReceiveBuffer(int bytes) { ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes)); }

  void SendRaw(const std::string& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
      const ssize_t n = ::send(fd_, bytes.data() + done, bytes.size() - done, MSG_NOSIGNAL);
      if (n <= 0) throw std::runtime_error("WsTestClient: send failed");
      done += static_cast<std::size_t>(n);
    }
  }

  static std::string Request(const std::string& path, const std::string& key) {
    return "GET " + path + " HTTP/1.1\r\nHost: 127.0.0.1\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
           "Sec-WebSocket-Key: " + key + "\r\nSec-WebSocket-Version: 13\r\n\r\n";
  }

  /// The response head (through the blank line), or "" if none came within timeout_s. Bytes
  /// after it stay buffered for ReadFrame.
  std::string ReadHead(double timeout_s) {
    const auto t0 = Clock::now();
    for (;;) {
      const std::string got(buffer_.begin(), buffer_.end());
      const std::size_t end = got.find("\r\n\r\n");
      if (end != std::string::npos) {
        buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<long>(end + 4));
        return got.substr(0, end + 4);
      }
      if (!Fill(Remaining(t0, timeout_s))) return "";
    }
  }
  /// Everything until the server closes (an HTTP error response), within timeout_s.
  std::string ReadAll(double timeout_s) {
    const auto t0 = Clock::now();
    while (Fill(Remaining(t0, timeout_s))) {
    }
    return std::string(buffer_.begin(), buffer_.end());
  }

  /// Sends the upgrade request (RFC key) and returns true on a 101 with the RFC's accept.
  bool Handshake(const std::string& path = "/live") {
    SendRaw(Request(path, kRfcKey));
    const std::string head = ReadHead(5.0);
    return head.rfind("HTTP/1.1 101 ", 0) == 0 &&
           head.find("Sec-WebSocket-Accept: " + std::string(kRfcAccept) + "\r\n") != std::string::npos;
  }

  /// The next frame within timeout_s; nullopt on timeout or EOF. Throws on a masked server frame.
  std::optional<Frame> ReadFrame(double timeout_s) {
    const auto t0 = Clock::now();
    for (;;) {
      if (buffer_.size() >= 2) {
        const std::uint8_t b0 = buffer_[0], b1 = buffer_[1];
        if (b1 & 0x80) throw std::runtime_error("WsTestClient: the server sent a masked frame");
        const int marker = b1 & 0x7F;
        std::uint64_t length = static_cast<std::uint64_t>(marker);
        const std::size_t header = marker == 126 ? 4 : marker == 127 ? 10 : 2;
        if (buffer_.size() >= header) {
          if (marker == 126) length = (std::uint64_t{buffer_[2]} << 8) | buffer_[3];
          if (marker == 127) {
            length = 0;
            for (std::size_t i = 2; i < 10; ++i) length = (length << 8) | buffer_[i];
          }
          if (buffer_.size() >= header + length) {
            Frame f;
            f.fin = (b0 & 0x80) != 0;
            f.opcode = b0 & 0x0F;
            f.payload.assign(buffer_.begin() + static_cast<long>(header),
                             buffer_.begin() + static_cast<long>(header + length));
            buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<long>(header + length));
            return f;
          }
        }
      }
      if (!Fill(Remaining(t0, timeout_s))) return std::nullopt;
    }
  }

  /// Sends a frame, masked with a random key unless `masked` is false.
  void SendFrame(int opcode, const std::vector<std::uint8_t>& payload, bool fin = true, bool masked = true) {
    std::string f;
    f.push_back(static_cast<char>((fin ? 0x80 : 0) | opcode));
    const char mask_bit = masked ? static_cast<char>(0x80) : 0;
    if (payload.size() < 126) {
      f.push_back(static_cast<char>(mask_bit | static_cast<char>(payload.size())));
    } else if (payload.size() <= 0xFFFF) {
      f.push_back(static_cast<char>(mask_bit | 126));
      f.push_back(static_cast<char>(payload.size() >> 8));
      f.push_back(static_cast<char>(payload.size() & 0xFF));
    } else {
      f.push_back(static_cast<char>(mask_bit | 127));
      for (int i = 7; i >= 0; --i) f.push_back(static_cast<char>((payload.size() >> (8 * i)) & 0xFF));
    }
    std::uint8_t key[4] = {0, 0, 0, 0};
    if (masked) {
      for (std::uint8_t& k : key) k = static_cast<std::uint8_t>(rng_());
      f.append(reinterpret_cast<const char*>(key), 4);
    }
    for (std::size_t i = 0; i < payload.size(); ++i) f.push_back(static_cast<char>(payload[i] ^ key[i % 4]));
    SendRaw(f);
  }
  void SendClose(std::uint16_t code, const std::string& reason = "") {
    std::vector<std::uint8_t> p = {static_cast<std::uint8_t>(code >> 8), static_cast<std::uint8_t>(code & 0xFF)};
    p.insert(p.end(), reason.begin(), reason.end());
    SendFrame(0x8, p);
  }
  static std::uint16_t CloseCode(const Frame& f) {
    return f.payload.size() >= 2 ? static_cast<std::uint16_t>((f.payload[0] << 8) | f.payload[1]) : 0;
  }

  /// True if the server closes the TCP connection within timeout_s (bytes before it discarded).
  bool WaitEof(double timeout_s) {
    const auto t0 = Clock::now();
    for (;;) {
      const double left = Remaining(t0, timeout_s);
      if (left <= 0) return false;
      pollfd p{fd_, POLLIN, 0};
      if (::poll(&p, 1, static_cast<int>(left * 1e3) + 1) <= 0) continue;
      std::uint8_t scratch[65536];
      const ssize_t n = ::recv(fd_, scratch, sizeof(scratch), 0);
      if (n <= 0) return true;
    }
  }

  int fd() const { return fd_; }

 private:
  using Clock = std::chrono::steady_clock;
  static double Remaining(Clock::time_point t0, double timeout_s) {
    return timeout_s - std::chrono::duration<double>(Clock::now() - t0).count();
  }
  // One recv within `seconds`; false on timeout or EOF.
  bool Fill(double seconds) {
    if (seconds <= 0 || fd_ < 0) return false;
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(seconds * 1e3) + 1) <= 0) return false;
    std::uint8_t chunk[65536];
    const ssize_t n = ::recv(fd_, chunk, sizeof(chunk), 0);
    if (n <= 0) return false;
    buffer_.insert(buffer_.end(), chunk, chunk + n);
    return true;
  }

  int fd_ = -1;
  std::vector<std::uint8_t> buffer_;
  std::mt19937 rng_;
};

}  // namespace spinner::viewer::testing
