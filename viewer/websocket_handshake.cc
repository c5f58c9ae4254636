#include "spinner/viewer/websocket_handshake.h"

#include <openssl/evp.h>

#include <cctype>
#include <stdexcept>

namespace spinner::viewer {
namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
constexpr char kGuid[] = "258EAFA5-E914-47DA-95CA-C5AB0DC85B11";

int Base64Value(char c) {
  if (c >= 'A' && c <= 'Z') return c - 'A';
  if (c >= 'a' && c <= 'z') return c - 'a' + 26;
  if (c >= '0' && c <= '9') return c - '0' + 52;
  if (c == '+') return 62;
  if (c == '/') return 63;
  return -1;
}

std::string Lower(std::string_view s) {
  std::string out(s);
  for (char& c : out) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return out;
}

std::string_view Trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

// True if the comma-separated token list `value` holds `token` (case-insensitive).
bool HasToken(std::string_view value, std::string_view token) {
  const std::string want = Lower(token);
  while (!value.empty()) {
    const std::size_t comma = value.find(',');
    const std::string_view item = Trim(value.substr(0, comma));
    if (Lower(item) == want) return true;
    if (comma == std::string_view::npos) break;
    value.remove_prefix(comma + 1);
  }
  return false;
}

UpgradeDecision Refuse(int status, std::string reason) {
  UpgradeDecision d;
  d.status = status;
  d.reason = std::move(reason);
  return d;
}

const char* StatusText(int status) {
  switch (status) {
    case 400: return "Bad Request";
    case 404: return "Not Found";
    case 405: return "Method Not Allowed";
    case 426: return "Upgrade Required";
    case 431: return "Request Header Fields Too Large";
    case 503: return "Service Unavailable";
    default: return "Error";
  }
}

}  // namespace

std::string Base64Encode(const std::uint8_t* data, std::size_t size) {
  std::string out;
  out.reserve((size + 2) / 3 * 4);
  for (std::size_t i = 0; i < size; i += 3) {
    const std::size_t n = size - i < 3 ? size - i : 3;
    std::uint32_t v = static_cast<std::uint32_t>(data[i]) << 16;
    if (n > 1) v |= static_cast<std::uint32_t>(data[i + 1]) << 8;
    if (n > 2) v |= data[i + 2];
    out.push_back(kAlphabet[(v >> 18) & 63]);
    out.push_back(kAlphabet[(v >> 12) & 63]);
    out.push_back(n > 1 ? kAlphabet[(v >> 6) & 63] : '=');
    out.push_back(n > 2 ? kAlphabet[v & 63] : '=');
  }
  return out;
}

std::optional<std::vector<std::uint8_t>> Base64Decode(std::string_view text) {
  if (text.size() % 4 != 0) return std::nullopt;
  std::vector<std::uint8_t> out;
  out.reserve(text.size() / 4 * 3);
  for (std::size_t i = 0; i < text.size(); i += 4) {
    const bool last = i + 4 == text.size();
    int pad = 0;
    std::uint32_t v = 0;
    for (std::size_t j = 0; j < 4; ++j) {
      const char c = text[i + j];
      if (c == '=') {
        // '=' only in the last quantum's last two places, and nothing but '=' after it.
        if (!last || j < 2) return std::nullopt;
        ++pad;
        v <<= 6;
        continue;
      }
      const int x = Base64Value(c);
      if (x < 0 || pad > 0) return std::nullopt;
      v = (v << 6) | static_cast<std::uint32_t>(x);
    }
    out.push_back(static_cast<std::uint8_t>(v >> 16));
    if (pad < 2) out.push_back(static_cast<std::uint8_t>(v >> 8));
    if (pad < 1) out.push_back(static_cast<std::uint8_t>(v));
  }
  return out;
}

std::vector<std::uint8_t> Sha1(std::string_view data) {
  std::vector<std::uint8_t> digest(EVP_MAX_MD_SIZE);
  unsigned int length = 0;
  if (EVP_Digest(data.data(), data.size(), digest.data(), &length, EVP_sha1(), nullptr) != 1 || length != 20) {
    throw std::runtime_error("Sha1: OpenSSL's EVP_Digest(SHA-1) failed");
  }
  digest.resize(length);
  return digest;
}

std::string WebSocketAccept(std::string_view key) {
  std::string text(key);
  text += kGuid;
  const std::vector<std::uint8_t> digest = Sha1(text);
  return Base64Encode(digest.data(), digest.size());
}

UpgradeDecision ParseUpgradeRequest(std::string_view head, std::string_view path) {
  const std::size_t line_end = head.find("\r\n");
  if (line_end == std::string_view::npos) return Refuse(400, "the request has no CRLF-terminated request line");
  const std::string_view request_line = head.substr(0, line_end);
  const std::size_t sp1 = request_line.find(' ');
  const std::size_t sp2 = sp1 == std::string_view::npos ? sp1 : request_line.find(' ', sp1 + 1);
  if (sp2 == std::string_view::npos || request_line.find(' ', sp2 + 1) != std::string_view::npos) {
    return Refuse(400, "malformed request line '" + std::string(request_line) + "' (expected 'GET " +
                           std::string(path) + " HTTP/1.1')");
  }
  const std::string_view method = request_line.substr(0, sp1);
  std::string_view target = request_line.substr(sp1 + 1, sp2 - sp1 - 1);
  const std::string_view version = request_line.substr(sp2 + 1);
  if (version != "HTTP/1.1") {
    return Refuse(400, "the WebSocket handshake needs HTTP/1.1, got '" + std::string(version) + "'");
  }
  if (method != "GET") return Refuse(405, "the WebSocket handshake is a GET, got " + std::string(method));
  target = target.substr(0, target.find('?'));
  if (target != path) {
    return Refuse(404, "no WebSocket at '" + std::string(target) + "': the stream is at " + std::string(path));
  }

  std::string host, upgrade, connection, key, version_header;
  bool have_host = false, have_key = false, have_version = false;
  std::size_t pos = line_end + 2;
  while (pos < head.size()) {
    const std::size_t end = head.find("\r\n", pos);
    if (end == std::string_view::npos) return Refuse(400, "a header line is not CRLF-terminated");
    const std::string_view line = head.substr(pos, end - pos);
    pos = end + 2;
    if (line.empty()) break;  // the blank line ending the head
    const std::size_t colon = line.find(':');
    if (colon == std::string_view::npos || colon == 0) {
      return Refuse(400, "malformed header line '" + std::string(line) + "' (no 'name: value')");
    }
    const std::string name = Lower(line.substr(0, colon));
    const std::string_view value = Trim(line.substr(colon + 1));
    if (name == "host") {
      have_host = true;
    } else if (name == "upgrade") {
      upgrade += std::string(value) + ",";
    } else if (name == "connection") {
      connection += std::string(value) + ",";
    } else if (name == "sec-websocket-key") {
      key = value;
      have_key = true;
    } else if (name == "sec-websocket-version") {
      version_header = value;
      have_version = true;
    }
  }
  if (!HasToken(upgrade, "websocket")) {
    return Refuse(426, "not a WebSocket upgrade request (no 'Upgrade: websocket' header); the stream at " +
                           std::string(path) + " speaks WebSocket only");
  }
  if (!HasToken(connection, "upgrade")) return Refuse(400, "the request has no 'Connection: Upgrade' header");
  if (!have_host) return Refuse(400, "the request has no Host header");
  if (!have_version || version_header != "13") {
    return Refuse(426, "Sec-WebSocket-Version must be 13, got '" + (have_version ? version_header : "") + "'");
  }
  if (!have_key) return Refuse(400, "the request has no Sec-WebSocket-Key header");
  const auto decoded = Base64Decode(key);
  if (!decoded || decoded->size() != 16) {
    return Refuse(400, "Sec-WebSocket-Key '" + key + "' is not the base64 of 16 bytes");
  }
  UpgradeDecision d;
  d.status = 101;
  d.key = key;
  return d;
}

std::string AcceptResponse(std::string_view key) {
  return "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\nSec-WebSocket-Accept: " +
         WebSocketAccept(key) + "\r\n\r\n";
}

std::string ErrorResponse(int status, std::string_view reason) {
  const std::string body = std::string(reason) + "\n";
  std::string r = "HTTP/1.1 " + std::to_string(status) + " " + StatusText(status) + "\r\n";
  r += "Content-Type: text/plain; charset=utf-8\r\nContent-Length: " + std::to_string(body.size()) +
       "\r\nConnection: close\r\n";
  if (status == 426) r += "Sec-WebSocket-Version: 13\r\n";
  r += "\r\n" + body;
  return r;
}

}  // namespace spinner::viewer
