#include "spinner/viewer/live_stream_config.h"

#include <stdexcept>
#include <utility>

namespace spinner::viewer {

std::unique_ptr<LiveStream> MakeLiveStream(const study::Config& config, std::string manifest_json,
                                           LiveStreamParams params) {
  constexpr char kKey[] = "viewer.live_port";
  const int port = config.GetInt(kKey);
  if (port == 0) return nullptr;
  if (port < 0 || port > 65535) config.ThrowInvalid(kKey, "a TCP port is 1..65535 (0: no live stream)");
  params.server.port = port;
  try {
    return std::make_unique<LiveStream>(std::move(manifest_json), params);
  } catch (const std::runtime_error& e) {  // the port cannot be had: say which key chose it
    config.ThrowInvalid(kKey, e.what());
  }
}

}  // namespace spinner::viewer
