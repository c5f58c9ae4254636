// WebSocketServer against an independent client (tests/viewer/ws_test_client.h) on loopback:
// the handshake, messages of every length class (and in two pieces), bad requests answered
// with HTTP errors while the server keeps serving, Ping/Pong, the close handshake both ways,
// protocol errors, the client limit, a port in use, and the parameters' checks.
#include "spinner/viewer/websocket_server.h"

#include <gtest/gtest.h>

#include <chrono>
#include <deque>
#include <functional>
#include <memory>
#include <mutex>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "tests/test_utilities/expect_message.h"
#include "tests/viewer/ws_test_client.h"

namespace spinner::viewer {
namespace {

using testing::WsTestClient;

// A MessageSource for the tests: a queue of messages per open client (each message kept as
// two pieces, split at its middle, so that the server's two-piece sends are exercised).
class QueueSource final : public MessageSource {
 public:
  void OnOpen(int client) override {
    std::lock_guard<std::mutex> lock(mutex_);
    open_.insert(client);
    queues_[client].clear();
  }
  void OnClose(int client) override {
    std::lock_guard<std::mutex> lock(mutex_);
    open_.erase(client);
    ++closes_;
  }
  bool Front(int client, WebSocketMessage* m) override {
    std::lock_guard<std::mutex> lock(mutex_);
    auto& q = queues_[client];
    if (q.empty()) return false;
    const auto& [opcode, bytes] = q.front();
    const std::size_t half = bytes.size() / 2;
    m->opcode = opcode;
    m->data[0] = reinterpret_cast<const std::uint8_t*>(bytes.data());
    m->size[0] = half;
    m->data[1] = reinterpret_cast<const std::uint8_t*>(bytes.data()) + half;
    m->size[1] = bytes.size() - half;
    return true;
  }
  void Pop(int client) override {
    std::lock_guard<std::mutex> lock(mutex_);
    queues_[client].pop_front();
  }
  // Queues `bytes` for every open client.
  void Post(WebSocketOpcode opcode, const std::string& bytes) {
    std::lock_guard<std::mutex> lock(mutex_);
    for (int c : open_) queues_[c].emplace_back(opcode, bytes);
  }
  int open() {
    std::lock_guard<std::mutex> lock(mutex_);
    return static_cast<int>(open_.size());
  }
  int closes() {
    std::lock_guard<std::mutex> lock(mutex_);
    return closes_;
  }

 private:
  std::mutex mutex_;
  std::set<int> open_;
  std::deque<std::pair<WebSocketOpcode, std::string>> queues_[64];
  int closes_ = 0;
};

// Waits (bounded) for `predicate`.
template <typename F>
bool Eventually(F predicate, double timeout_s = 5.0) {
  const auto t0 = std::chrono::steady_clock::now();
  while (std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < timeout_s) {
    if (predicate()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  return predicate();
}

std::string Pattern(std::size_t n, unsigned seed) {
  std::string s(n, '\0');
  for (std::size_t i = 0; i < n; ++i) s[i] = static_cast<char>((i * 131 + seed * 17 + (i >> 8)) & 0xFF);
  return s;
}

struct Fixture {
  explicit Fixture(WebSocketServerParams p = {}) : server(p, &source) {}
  QueueSource source;
  WebSocketServer server;
};

TEST(WebSocketServerTest, HandshakeThenMessagesOfEveryLengthByteIdentical) {
  Fixture f;
  EXPECT_GT(f.server.port(), 0);
  EXPECT_EQ(f.server.url(), "ws://127.0.0.1:" + std::to_string(f.server.port()) + "/live");
  WsTestClient client(f.server.port());
  ASSERT_TRUE(client.Handshake());
  ASSERT_TRUE(Eventually([&] { return f.source.open() == 1; }));
  EXPECT_EQ(f.server.clients_open(), 1);
  const std::vector<std::size_t> sizes = {0, 1, 125, 126, 127, 65535, 65536, 300000};
  f.source.Post(WebSocketOpcode::kText, "{\"hello\": 1}");
  for (std::size_t i = 0; i < sizes.size(); ++i) f.source.Post(WebSocketOpcode::kBinary, Pattern(sizes[i], static_cast<unsigned>(i)));
  f.server.Wake();
  auto text = client.ReadFrame(5.0);
  ASSERT_TRUE(text.has_value());
  EXPECT_TRUE(text->fin);
  EXPECT_EQ(text->opcode, 0x1);
  EXPECT_EQ(text->text(), "{\"hello\": 1}");
  for (std::size_t i = 0; i < sizes.size(); ++i) {
    auto m = client.ReadFrame(5.0);
    ASSERT_TRUE(m.has_value()) << sizes[i];
    EXPECT_TRUE(m->fin);
    EXPECT_EQ(m->opcode, 0x2);
    EXPECT_EQ(m->text(), Pattern(sizes[i], static_cast<unsigned>(i))) << sizes[i];
  }
  EXPECT_TRUE(Eventually([&] { return f.server.messages_sent() == sizes.size() + 1; }));
}

TEST(WebSocketServerTest, TwoClientsEachGetEveryMessage) {
  Fixture f;
  WsTestClient a(f.server.port()), b(f.server.port());
  ASSERT_TRUE(a.Handshake());
  ASSERT_TRUE(b.Handshake());
  ASSERT_TRUE(Eventually([&] { return f.source.open() == 2; }));
  for (int i = 0; i < 50; ++i) f.source.Post(WebSocketOpcode::kBinary, Pattern(1000 + static_cast<std::size_t>(i), 3));
  for (WsTestClient* c : {&a, &b}) {
    for (int i = 0; i < 50; ++i) {
      auto m = c->ReadFrame(5.0);
      ASSERT_TRUE(m.has_value()) << i;
      EXPECT_EQ(m->text(), Pattern(1000 + static_cast<std::size_t>(i), 3));
    }
  }
}

struct BadRequest {
  std::string request;
  const char* status_line;
  const char* piece;
};

TEST(WebSocketServerTest, BadHandshakesGetAnHttpErrorAndTheServerKeepsServing) {
  Fixture f;
  const std::vector<BadRequest> cases = {
      {WsTestClient::Request("/nope", testing::kRfcKey), "HTTP/1.1 404 Not Found", "/nope"},
      {"GET /live HTTP/1.1\r\nHost: x\r\n\r\n", "HTTP/1.1 426 Upgrade Required", "Upgrade: websocket"},
      {"POST /live HTTP/1.1\r\nHost: x\r\n\r\n", "HTTP/1.1 405 Method Not Allowed", "POST"},
      {WsTestClient::Request("/live", "short"), "HTTP/1.1 400 Bad Request", "16 bytes"},
      {"hello\r\n\r\n", "HTTP/1.1 400 Bad Request", "malformed request line"},
      {"GET /live HTTP/1.1\r\nX: " + std::string(9000, 'a'), "HTTP/1.1 431", "8192 bytes"},
  };
  for (const BadRequest& c : cases) {
    WsTestClient bad(f.server.port());
    bad.SendRaw(c.request);
    const std::string reply = bad.ReadAll(5.0);  // the server closes after its answer
    EXPECT_EQ(reply.rfind(c.status_line, 0), 0u) << reply;
    EXPECT_NE(reply.find(c.piece), std::string::npos) << reply;
  }
  EXPECT_EQ(f.server.handshakes_rejected(), cases.size());
  WsTestClient good(f.server.port());
  ASSERT_TRUE(good.Handshake());
  ASSERT_TRUE(Eventually([&] { return f.source.open() == 1; }));
  f.source.Post(WebSocketOpcode::kText, "still here");
  auto m = good.ReadFrame(5.0);
  ASSERT_TRUE(m.has_value());
  EXPECT_EQ(m->text(), "still here");
}

TEST(WebSocketServerTest, PingGetsPongAndClientDataIsIgnored) {
  Fixture f;
  WsTestClient c(f.server.port());
  ASSERT_TRUE(c.Handshake());
  c.SendFrame(0x1, {'i', 'g', 'n', 'o', 'r', 'e', 'd'});
  c.SendFrame(0x2, {1, 2, 3}, /*fin=*/false);
  c.SendFrame(0x9, {'p', '1'});  // a control frame between the fragments is allowed
  c.SendFrame(0x0, {4, 5}, /*fin=*/true);
  c.SendFrame(0xA, {'u'});       // an unsolicited Pong: ignored
  const std::vector<std::uint8_t> ping(125, 0x5A);
  c.SendFrame(0x9, ping);
  auto p1 = c.ReadFrame(5.0);
  ASSERT_TRUE(p1.has_value());
  EXPECT_EQ(p1->opcode, 0xA);
  EXPECT_EQ(p1->text(), "p1");
  auto p2 = c.ReadFrame(5.0);
  ASSERT_TRUE(p2.has_value());
  EXPECT_EQ(p2->opcode, 0xA);
  EXPECT_EQ(p2->payload, ping);
  EXPECT_FALSE(c.ReadFrame(0.1).has_value());  // nothing else came back
  EXPECT_EQ(f.server.protocol_errors(), 0u);
  EXPECT_EQ(f.server.clients_open(), 1);
}

TEST(WebSocketServerTest, ClientCloseIsEchoedThenTheServerClosesTcp) {
  Fixture f;
  WsTestClient c(f.server.port());
  ASSERT_TRUE(c.Handshake());
  ASSERT_TRUE(Eventually([&] { return f.source.open() == 1; }));
  c.SendClose(4321, "bye");
  auto echo = c.ReadFrame(5.0);
  ASSERT_TRUE(echo.has_value());
  EXPECT_EQ(echo->opcode, 0x8);
  EXPECT_EQ(WsTestClient::CloseCode(*echo), 4321);
  EXPECT_TRUE(c.WaitEof(5.0));
  EXPECT_TRUE(Eventually([&] { return f.source.closes() == 1 && f.server.clients_open() == 0; }));
}

TEST(WebSocketServerTest, ProtocolErrorsCloseWithTheirStatus) {
  WebSocketServerParams p;
  p.max_client_payload_bytes = 200;
  Fixture f(p);
  struct Case {
    std::function<void(WsTestClient&)> send;
    std::uint16_t code;
  };
  const std::vector<Case> cases = {
      {[](WsTestClient& c) { c.SendFrame(0x1, {'x'}, true, /*masked=*/false); }, 1002},
      {[](WsTestClient& c) { c.SendFrame(0x2, std::vector<std::uint8_t>(201, 1)); }, 1009},
      {[](WsTestClient& c) { c.SendFrame(0x0, {1}); }, 1002},           // continuation of nothing
      {[](WsTestClient& c) { c.SendClose(1005); }, 1002},               // a code never on the wire
      {[](WsTestClient& c) { c.SendFrame(0x8, {3}); }, 1002},           // a 1-byte Close payload
      {[](WsTestClient& c) { c.SendFrame(0x5, {}); }, 1002},            // a reserved opcode
  };
  for (std::size_t i = 0; i < cases.size(); ++i) {
    WsTestClient c(f.server.port());
    ASSERT_TRUE(c.Handshake());
    cases[i].send(c);
    auto close = c.ReadFrame(5.0);
    ASSERT_TRUE(close.has_value()) << i;
    EXPECT_EQ(close->opcode, 0x8) << i;
    EXPECT_EQ(WsTestClient::CloseCode(*close), cases[i].code) << i;
    EXPECT_TRUE(c.WaitEof(5.0)) << i;
  }
  EXPECT_EQ(f.server.protocol_errors(), cases.size());
}

TEST(WebSocketServerTest, StoppingSendsGoingAwayAndWaitsForTheAnswer) {
  auto f = std::make_unique<Fixture>();
  WsTestClient c(f->server.port());
  ASSERT_TRUE(c.Handshake());
  ASSERT_TRUE(Eventually([&] { return f->source.open() == 1; }));
  std::thread stopper([&] { f.reset(); });
  auto close = c.ReadFrame(5.0);
  ASSERT_TRUE(close.has_value());
  EXPECT_EQ(close->opcode, 0x8);
  EXPECT_EQ(WsTestClient::CloseCode(*close), 1001);
  c.SendClose(1000);
  EXPECT_TRUE(c.WaitEof(5.0));
  stopper.join();
}

TEST(WebSocketServerTest, HandshakeTimeoutAndClientLimit) {
  WebSocketServerParams p;
  p.max_clients = 2;
  p.handshake_timeout_s = 0.2;
  Fixture f(p);
  WsTestClient silent(f.server.port());  // connects, never asks: closed at the timeout
  EXPECT_TRUE(silent.WaitEof(5.0));
  WsTestClient a(f.server.port()), b(f.server.port());
  ASSERT_TRUE(a.Handshake());
  ASSERT_TRUE(b.Handshake());
  WsTestClient third(f.server.port());
  const std::string reply = third.ReadAll(5.0);
  EXPECT_EQ(reply.rfind("HTTP/1.1 503 Service Unavailable", 0), 0u) << reply;
  EXPECT_NE(reply.find("at most 2 clients"), std::string::npos) << reply;
  a.Close();
  ASSERT_TRUE(Eventually([&] { return f.server.clients_open() == 1; }));
  WsTestClient fourth(f.server.port());
  EXPECT_TRUE(fourth.Handshake());
}

TEST(WebSocketServerTest, PortInUseIsAClearError) {
  Fixture f;
  WebSocketServerParams p;
  p.port = f.server.port();
  QueueSource other;
  const std::string where = "cannot listen on 127.0.0.1:" + std::to_string(p.port);
  EXPECT_MESSAGE(WebSocketServer(p, &other), where.c_str(), "Address already in use");
}

TEST(WebSocketServerTest, ValidateNamesTheField) {
  QueueSource s;
  auto with = [&](auto change) {
    WebSocketServerParams p;
    change(p);
    return [p, &s] { WebSocketServer server(p, &s); };
  };
  EXPECT_MESSAGE(with([](auto& p) { p.address = "0.0.0.0"; })(), "address", "loopback", "0.0.0.0");
  EXPECT_MESSAGE(with([](auto& p) { p.address = "::1"; })(), "address");
  EXPECT_MESSAGE(with([](auto& p) { p.port = 70000; })(), "port", "70000");
  EXPECT_MESSAGE(with([](auto& p) { p.path = "live"; })(), "path", "'live'");
  EXPECT_MESSAGE(with([](auto& p) { p.max_clients = 0; })(), "max_clients");
  EXPECT_MESSAGE(with([](auto& p) { p.poll_period_s = 0; })(), "poll_period_s");
  EXPECT_MESSAGE(with([](auto& p) { p.handshake_timeout_s = -1; })(), "handshake_timeout_s");
  EXPECT_MESSAGE(with([](auto& p) { p.close_timeout_s = 0; })(), "close_timeout_s");
  EXPECT_MESSAGE(with([](auto& p) { p.max_client_payload_bytes = 100; })(), "max_client_payload_bytes");
  EXPECT_MESSAGE(with([](auto& p) { p.send_buffer_bytes = -1; })(), "send_buffer_bytes");
  EXPECT_MESSAGE(WebSocketServer(WebSocketServerParams{}, nullptr), "source is null");
}

}  // namespace
}  // namespace spinner::viewer
