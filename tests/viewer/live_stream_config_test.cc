// MakeLiveStream: viewer.live_port 0 opens nothing; a port opens ws://127.0.0.1:PORT/live; a
// bad or taken port is a ConfigError naming the key.
#include "spinner/viewer/live_stream_config.h"

#include <gtest/gtest.h>

#include "tests/test_utilities/expect_message.h"
#include "tests/viewer/ws_test_client.h"

namespace spinner::viewer {
namespace {

const char kManifest[] = R"({"format": "spinner-replay", "version": 1, "live": true, "layers": {}})";

TEST(LiveStreamConfigTest, ZeroIsOffAPortOpensTheStream) {
  study::Config config = study::Config::FromDefaults(kLiveStreamConfigYaml);
  EXPECT_EQ(MakeLiveStream(config, kManifest), nullptr);

  int port = 0;
  {
    LiveStream probe(kManifest);  // a port the kernel just had free
    port = probe.port();
  }
  config.Set("viewer.live_port", std::to_string(port));
  std::unique_ptr<LiveStream> stream = MakeLiveStream(config, kManifest);
  ASSERT_NE(stream, nullptr);
  EXPECT_EQ(stream->url(), "ws://127.0.0.1:" + std::to_string(port) + "/live");
  testing::WsTestClient client(port);
  ASSERT_TRUE(client.Handshake());
  auto manifest = client.ReadFrame(5.0);
  ASSERT_TRUE(manifest.has_value());
  EXPECT_EQ(manifest->text(), kManifest);

  // The same port again: in use, and the message says which key asked for it.
  EXPECT_MESSAGE(MakeLiveStream(config, kManifest), "viewer.live_port", "--set viewer.live_port=",
                 "Address already in use");
}

TEST(LiveStreamConfigTest, APortOutOfRangeNamesTheKey) {
  study::Config config = study::Config::FromDefaults(kLiveStreamConfigYaml);
  config.Set("viewer.live_port", "70000");
  EXPECT_MESSAGE(MakeLiveStream(config, kManifest), "viewer.live_port", "1..65535");
  config.Set("viewer.live_port", "-1");
  EXPECT_MESSAGE(MakeLiveStream(config, kManifest), "viewer.live_port", "1..65535");
}

}  // namespace
}  // namespace spinner::viewer
