#include "spinner/viewer/live_stream_config.h"

#include <stdexcept>
#include <utility>

namespace spinner::viewer {
namespace {
constexpr char kKey[] = "viewer.live_port";
}  // namespace

std::unique_ptr<LiveStream> MakeLiveStream(const study::Config& config, std::string manifest_json,
                                           LiveStreamParams params) {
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

void CheckLiveStreamKey(study::Archive* a) { a->Check(kKey, study::Between(0, 65535)); }

void SetLiveStreamResults(const LiveStream& live, study::Results* results) {
  const LiveStreamCounters c = live.counters();
  results->Set("viewer.live.url", live.url());
  results->Set("viewer.live.records_written", static_cast<double>(c.records_written));
  results->Set("viewer.live.records_sent", static_cast<double>(c.records_sent));
  results->Set("viewer.live.dropped.queue_full", static_cast<double>(c.dropped_queue_full));
  results->Set("viewer.live.dropped.too_large", static_cast<double>(c.dropped_too_large));
  results->Set("viewer.live.dropped.disconnected", static_cast<double>(c.dropped_disconnected));
}

}  // namespace spinner::viewer
