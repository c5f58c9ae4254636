#pragma once
/// @file
/// The live stream from a study's configuration (docs/replay.md, "Live"): the key
/// `viewer.live_port` (an integer; 0, the default, turns the stream off) and the function the
/// flyers (spinner-fly, spinner-fcu-emulator) call to open the stream it asks for.
/// @code
///   viewer:
///     live_port: 0    # ws://127.0.0.1:PORT/live streams the replay's layers (0: off)
/// @endcode

#include <memory>
#include <string>

#include "spinner/study/archive.h"
#include "spinner/study/config.h"
#include "spinner/study/results.h"
#include "spinner/viewer/live_stream.h"

namespace spinner::viewer {

/// The YAML a flyer adds to its defaults for the key.
inline constexpr char kLiveStreamConfigYaml[] =
    "viewer:\n"
    "  live_port: 0    # ws://127.0.0.1:PORT/live streams the replay's layers (0: off)\n";

/// Declares viewer.live_port's range (0..65535) to a study's archive (every key has one).
void CheckLiveStreamKey(study::Archive* a);

/// nullptr if `config`'s viewer.live_port is 0; else a LiveStream listening on
/// 127.0.0.1:live_port (path /live, the other parameters from `params`) that sends
/// `manifest_json` first. A port outside 1..65535, or one that cannot be had (in use), throws
/// study::ConfigError naming the key and where its value came from, with the reason.
std::unique_ptr<LiveStream> MakeLiveStream(const study::Config& config, std::string manifest_json,
                                           LiveStreamParams params = {});

/// The stream's URL and counters into a study's results.json: viewer.live.{url,
/// records_written, records_sent, dropped.{queue_full, too_large, disconnected}}.
void SetLiveStreamResults(const LiveStream& live, study::Results* results);

}  // namespace spinner::viewer
