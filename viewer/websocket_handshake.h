#pragma once
/// @file
/// The WebSocket opening handshake (RFC 6455 section 4), server side, as pure functions: the
/// WebSocketServer feeds them the bytes a client sent and writes back what they return.
///
/// A client asks to upgrade with an HTTP/1.1 GET of the server's path:
/// @code
///   GET /live HTTP/1.1
///   Host: 127.0.0.1:PORT
///   Upgrade: websocket
///   Connection: Upgrade
///   Sec-WebSocket-Key: <base64 of 16 random bytes>
///   Sec-WebSocket-Version: 13
/// @endcode
/// and the server accepts with 101 Switching Protocols and
/// Sec-WebSocket-Accept = base64(SHA-1(key + "258EAFA5-E914-47DA-95CA-C5AB0DC85B11")).
/// Anything else gets an HTTP error naming what is wrong: 405 (not GET), 404 (another path),
/// 426 (no Upgrade: websocket, or a version other than 13, with Sec-WebSocket-Version: 13),
/// 400 (no Host, no Connection: upgrade, a key that is not base64 of 16 bytes, a malformed
/// request line or header line, not HTTP/1.1). Header names and the Upgrade and Connection
/// tokens are case-insensitive.

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace spinner::viewer {

/// Standard base64 (RFC 4648 section 4) with padding.
std::string Base64Encode(const std::uint8_t* data, std::size_t size);
/// The bytes of strict padded base64 (length a multiple of 4, the RFC 4648 alphabet, '='
/// only at the end); nullopt for anything else.
std::optional<std::vector<std::uint8_t>> Base64Decode(std::string_view text);

/// The SHA-1 digest (FIPS 180-4) of `data`, from OpenSSL's libcrypto.
std::vector<std::uint8_t> Sha1(std::string_view data);

/// Sec-WebSocket-Accept for a client's Sec-WebSocket-Key (RFC 6455 section 4.2.2).
std::string WebSocketAccept(std::string_view key);

/// What ParseUpgradeRequest decided.
struct UpgradeDecision {
  int status = 400;    ///< 101: accept; else the HTTP error status to answer with
  std::string key;     ///< the client's Sec-WebSocket-Key (status 101)
  std::string reason;  ///< why not (status != 101), for the response body
};

/// Decides on a complete request head (up to and including the blank line) for `path`.
/// A query string ("/live?x") is ignored for the path match.
UpgradeDecision ParseUpgradeRequest(std::string_view head, std::string_view path);

/// The 101 response for an accepted key.
std::string AcceptResponse(std::string_view key);
/// An error response: status line, Content-Type text/plain, Content-Length, Connection:
/// close (and Sec-WebSocket-Version: 13 for 426), the reason as body. Unknown statuses are
/// named "Error".
std::string ErrorResponse(int status, std::string_view reason);

}  // namespace spinner::viewer
