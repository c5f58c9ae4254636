// The WebSocket handshake and framing against RFC 6455's own examples (sections 1.3 and
// 5.7), FIPS 180's SHA-1 vectors and RFC 4648's base64 vectors.
#include "spinner/viewer/websocket_handshake.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "spinner/viewer/websocket_frame.h"
#include "tests/viewer/ws_test_client.h"
#include "tests/test_utilities/hex.h"

namespace spinner::viewer {
namespace {

using ::spinner::testing::Hex;

std::string Encode(const std::string& s) {
  return Base64Encode(reinterpret_cast<const std::uint8_t*>(s.data()), s.size());
}

TEST(WebSocketHandshakeTest, AcceptIsRfc6455Section13KnownAnswer) {
  EXPECT_EQ(WebSocketAccept(testing::kRfcKey), testing::kRfcAccept);
  EXPECT_EQ(std::string(testing::kRfcAccept), "s3pPLMBiTxaQ9kYGzzhZRbK+xOo=");
}

TEST(WebSocketHandshakeTest, Sha1MatchesFips180Vectors) {
  EXPECT_EQ(Hex(Sha1("abc")), "a9993e364706816aba3e25717850c26c9cd0d89d");
  EXPECT_EQ(Hex(Sha1("")), "da39a3ee5e6b4b0d3255bfef95601890afd80709");
  EXPECT_EQ(Hex(Sha1("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq")),
            "84983e441c3bd26ebaae4aa1f95129e5e54670f1");
}

TEST(WebSocketHandshakeTest, Base64MatchesRfc4648Vectors) {
  const std::vector<std::pair<std::string, std::string>> vectors = {
      {"", ""}, {"f", "Zg=="}, {"fo", "Zm8="}, {"foo", "Zm9v"},
      {"foob", "Zm9vYg=="}, {"fooba", "Zm9vYmE="}, {"foobar", "Zm9vYmFy"}};
  for (const auto& [plain, coded] : vectors) {
    EXPECT_EQ(Encode(plain), coded);
    const auto back = Base64Decode(coded);
    ASSERT_TRUE(back.has_value()) << coded;
    EXPECT_EQ(std::string(back->begin(), back->end()), plain);
  }
  for (const char* bad : {"Zg=", "Zg===", "Z===", "Zm9v!A==", "Zg==Zm9v", "Z=g="}) {
    EXPECT_FALSE(Base64Decode(bad).has_value()) << bad;
  }
  const auto key = Base64Decode(testing::kRfcKey);
  ASSERT_TRUE(key.has_value());
  EXPECT_EQ(std::string(key->begin(), key->end()), "the sample nonce");
}

const std::string kGood =
    "GET /live?x=1 HTTP/1.1\r\nhost: 127.0.0.1:9\r\nUPGRADE: WebSocket\r\nConnection: keep-alive, Upgrade\r\n"
    "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\nSec-WebSocket-Version: 13\r\nOrigin: http://x\r\n\r\n";

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const std::size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return s.replace(at, from.size(), to);
}

TEST(WebSocketHandshakeTest, AcceptsAnUpgradeRequestCaseInsensitively) {
  const UpgradeDecision d = ParseUpgradeRequest(kGood, "/live");
  EXPECT_EQ(d.status, 101) << d.reason;
  EXPECT_EQ(d.key, testing::kRfcKey);
  EXPECT_EQ(AcceptResponse(d.key),
            "HTTP/1.1 101 Switching Protocols\r\nUpgrade: websocket\r\nConnection: Upgrade\r\n"
            "Sec-WebSocket-Accept: s3pPLMBiTxaQ9kYGzzhZRbK+xOo=\r\n\r\n");
}

TEST(WebSocketHandshakeTest, RefusesBadRequestsNamingWhatIsWrong) {
  struct Case {
    std::string request;
    int status;
    std::string piece;
  };
  const std::vector<Case> cases = {
      {Replace(kGood, "GET", "POST"), 405, "POST"},
      {Replace(kGood, "/live?x=1", "/other"), 404, "'/other'"},
      {Replace(kGood, "HTTP/1.1\r\nhost", "HTTP/1.0\r\nhost"), 400, "HTTP/1.0"},
      {Replace(kGood, "UPGRADE: WebSocket\r\n", ""), 426, "Upgrade: websocket"},
      {Replace(kGood, "keep-alive, Upgrade", "keep-alive"), 400, "Connection: Upgrade"},
      {Replace(kGood, "host: 127.0.0.1:9\r\n", ""), 400, "Host"},
      {Replace(kGood, "Version: 13", "Version: 8"), 426, "'8'"},
      {Replace(kGood, "Sec-WebSocket-Key: dGhlIHNhbXBsZSBub25jZQ==\r\n", ""), 400, "Sec-WebSocket-Key"},
      {Replace(kGood, "dGhlIHNhbXBsZSBub25jZQ==", "Zm9vYmFy"), 400, "16 bytes"},
      {Replace(kGood, "Origin: http://x", "no colon here"), 400, "no colon here"},
      {"GET /live\r\n\r\n", 400, "malformed request line"},
  };
  for (const Case& c : cases) {
    const UpgradeDecision d = ParseUpgradeRequest(c.request, "/live");
    EXPECT_EQ(d.status, c.status) << c.request;
    EXPECT_NE(d.reason.find(c.piece), std::string::npos) << d.reason << " lacks " << c.piece;
  }
}

TEST(WebSocketHandshakeTest, ErrorResponseIsWellFormedHttp) {
  const std::string r = ErrorResponse(426, "use version 13");
  EXPECT_EQ(r.rfind("HTTP/1.1 426 Upgrade Required\r\n", 0), 0u) << r;
  EXPECT_NE(r.find("\r\nSec-WebSocket-Version: 13\r\n"), std::string::npos);
  EXPECT_NE(r.find("\r\nContent-Length: 15\r\n"), std::string::npos) << r;
  EXPECT_EQ(r.substr(r.find("\r\n\r\n") + 4), "use version 13\n");
  EXPECT_EQ(ErrorResponse(404, "x").find("Sec-WebSocket-Version"), std::string::npos);
}

// RFC 6455 section 5.7's example frames.
TEST(WebSocketFrameTest, ServerHeadersMatchRfc6455Section57) {
  std::uint8_t h[kMaxServerHeaderBytes];
  ASSERT_EQ(EncodeServerFrameHeader(WebSocketOpcode::kText, 5, h), 2u);  // "Hello", unmasked
  EXPECT_EQ(Hex({h, h + 2}), "8105");
  ASSERT_EQ(EncodeServerFrameHeader(WebSocketOpcode::kBinary, 256, h), 4u);
  EXPECT_EQ(Hex({h, h + 4}), "827e0100");
  ASSERT_EQ(EncodeServerFrameHeader(WebSocketOpcode::kBinary, 65536, h), 10u);
  EXPECT_EQ(Hex({h, h + 10}), "827f0000000000010000");
  EXPECT_EQ(EncodeServerFrameHeader(WebSocketOpcode::kBinary, 125, h), 2u);
  EXPECT_EQ(EncodeServerFrameHeader(WebSocketOpcode::kBinary, 126, h), 4u);
  EXPECT_EQ(EncodeServerFrameHeader(WebSocketOpcode::kBinary, 65535, h), 4u);
}

TEST(WebSocketFrameTest, ParsesAndUnmasksRfc6455Section57MaskedHello) {
  std::vector<std::uint8_t> f = {0x81, 0x85, 0x37, 0xfa, 0x21, 0x3d, 0x7f, 0x9f, 0x4d, 0x51, 0x58};
  for (std::size_t cut = 0; cut < f.size(); ++cut) {
    EXPECT_EQ(ParseClientFrame(f.data(), cut, 4096).result, ClientFrame::Result::kIncomplete) << cut;
  }
  const ClientFrame c = ParseClientFrame(f.data(), f.size(), 4096);
  ASSERT_EQ(c.result, ClientFrame::Result::kFrame);
  EXPECT_TRUE(c.fin);
  EXPECT_EQ(c.opcode, WebSocketOpcode::kText);
  EXPECT_EQ(c.header_bytes, 6u);
  ASSERT_EQ(c.payload_bytes, 5u);
  Unmask(f.data() + 6, 5, c.mask);
  EXPECT_EQ(std::string(f.begin() + 6, f.end()), "Hello");
}

TEST(WebSocketFrameTest, RefusesFramesTheRfcForbids) {
  struct Case {
    std::vector<std::uint8_t> bytes;
    std::uint16_t code;
    const char* piece;
  };
  const std::vector<Case> cases = {
      {{0x81, 0x05, 'H', 'e', 'l', 'l', 'o'}, kCloseProtocolError, "not masked"},
      {{0xC1, 0x80, 0, 0, 0, 0}, kCloseProtocolError, "reserved bit"},
      {{0x83, 0x80, 0, 0, 0, 0}, kCloseProtocolError, "unknown opcode 3"},
      {{0x09, 0x80, 0, 0, 0, 0}, kCloseProtocolError, "fragmented"},
      {{0x89, 0xFE, 0x00, 0x7E}, kCloseProtocolError, "longer than 125"},
      {{0x82, 0xFF, 0x80, 0, 0, 0, 0, 0, 0, 0}, kCloseProtocolError, "top bit"},
      {{0x82, 0xFE, 0x10, 0x01}, kCloseTooBig, "4097 bytes exceeds the limit of 4096"},
  };
  for (const Case& c : cases) {
    const ClientFrame f = ParseClientFrame(c.bytes.data(), c.bytes.size(), 4096);
    ASSERT_EQ(f.result, ClientFrame::Result::kError) << Hex(c.bytes);
    EXPECT_EQ(f.close_code, c.code);
    EXPECT_NE(f.error.find(c.piece), std::string::npos) << f.error;
  }
}

TEST(WebSocketFrameTest, CloseCodesAPeerMaySend) {
  for (int code : {1000, 1001, 1002, 1003, 1007, 1008, 1009, 1010, 1011, 3000, 4999}) {
    EXPECT_TRUE(IsValidCloseCode(static_cast<std::uint16_t>(code))) << code;
  }
  for (int code : {0, 999, 1004, 1005, 1006, 1012, 1015, 2999, 5000}) {
    EXPECT_FALSE(IsValidCloseCode(static_cast<std::uint16_t>(code))) << code;
  }
}

}  // namespace
}  // namespace spinner::viewer
