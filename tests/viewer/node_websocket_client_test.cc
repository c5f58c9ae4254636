// Interop with an independent client: Node's built-in WebSocket (tests/viewer/node_client.js)
// receives LiveStream's manifest and records, byte for byte, and closes cleanly (code 1000,
// wasClean: our close handshake as a standard client sees it). Node is required: without it
// this test fails, it does not skip.
#include <gtest/gtest.h>

#include <chrono>
#include <cstdio>
#include <cstring>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "spinner/viewer/live_stream.h"
#include "tests/test_utilities/hex.h"

namespace spinner::viewer {
namespace {

using ::spinner::testing::Hex;

TEST(NodeWebSocketClientTest, ReceivesTheManifestAndRecordsAndClosesCleanly) {
  const std::string manifest = R"({"format": "spinner-replay", "version": 1, "live": true, "layers": {}})";
  LiveStream stream(manifest);
  const int kRecords = 60;
  const std::string command = std::string(SPINNER_NODE_EXECUTABLE) + " --experimental-websocket --no-warnings '" +
                              SPINNER_NODE_CLIENT_JS + "' " + stream.url() + " " + std::to_string(kRecords);
  FILE* node = popen(command.c_str(), "r");
  ASSERT_NE(node, nullptr) << command;
  bool connected = false;
  for (int i = 0; i < 2000 && !(connected = stream.counters().clients_connected == 1); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  std::vector<std::string> expected;
  if (connected) {
    for (int k = 0; k < kRecords; ++k) {
      // Poses of 104 bytes and, every tenth, a record over 64 KiB (70,000 bytes: 16-bit and
      // 64-bit length frames are both exercised).
      std::vector<std::uint8_t> payload(k % 10 == 0 ? 70000 : 104);
      const double t = 0.01 * k;
      std::memcpy(payload.data(), &t, 8);
      for (std::size_t i = 8; i < payload.size(); ++i) payload[i] = static_cast<std::uint8_t>(i * 13 + static_cast<std::size_t>(k));
      const Layer layer = k % 10 == 0 ? Layer::kFrames : Layer::kPoses;
      stream.Write(layer, payload.data(), payload.size());
      std::vector<std::uint8_t> message = {static_cast<std::uint8_t>(layer), 0, 0, 0};
      message.resize(4 + payload.size());
      std::memcpy(message.data() + 4, payload.data(), payload.size());
      expected.push_back(Hex(message));
    }
  }
  std::string output;
  char chunk[65536];
  while (std::fgets(chunk, sizeof(chunk), node) != nullptr) output += chunk;
  const int status = pclose(node);
  ASSERT_TRUE(connected) << "node never connected: " << command << "\n" << output;
  ASSERT_EQ(status, 0) << output.substr(0, 2000);
  const nlohmann::json got = nlohmann::json::parse(output, nullptr, /*allow_exceptions=*/false);
  ASSERT_FALSE(got.is_discarded()) << "node's output (" << output.size() << " bytes) is not one JSON line: "
                                   << output.substr(0, 300);
  EXPECT_EQ(got["manifest"], manifest);
  EXPECT_EQ(got["extraText"], 0);
  ASSERT_EQ(got["records"].size(), expected.size());
  for (std::size_t i = 0; i < expected.size(); ++i) {
    EXPECT_TRUE(got["records"][i] == expected[i]) << "record " << i;
  }
  EXPECT_EQ(got["code"], 1000);
  EXPECT_EQ(got["wasClean"], true);
  for (int i = 0; i < 500 && stream.counters().clients_connected != 0; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_EQ(stream.counters().clients_connected, 0);
  EXPECT_EQ(stream.counters().records_sent, static_cast<std::uint64_t>(kRecords));
}

}  // namespace
}  // namespace spinner::viewer
