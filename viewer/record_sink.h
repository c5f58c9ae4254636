#pragma once
/// @file
/// The replay's layers and where their records go (docs/replay.md): the replay files
/// (ReplayWriter), a live WebSocket stream (LiveStream), or both. A recorder encodes each record
/// once and hands its payload to every sink.

#include <cstddef>
#include <cstdint>

namespace spinner::viewer {

/// A replay layer; the value is its code on the live stream (docs/replay.md).
enum class Layer : std::uint8_t {
  kPoses = 1,
  kHorizon = 2,
  kFrames = 3,
  kLioMap = 4,
  kOccupancy = 5,
  kPlans = 6,
};

/// The layer's name in manifest.json ("poses", "horizon", "frames", "lio_map", "occupancy",
/// "plans").
const char* LayerName(Layer layer);

/// Where encoded records go.
class RecordSink {
 public:
  virtual ~RecordSink() = default;
  /// One record's payload as docs/replay.md defines it for `layer` (starting with its f64 time,
  /// `bytes` a multiple of 4), without the file's length prefix. The payload is only valid during
  /// the call. A sink on the wall clock must not block here (a live stream drops instead).
  virtual void Write(Layer layer, const std::uint8_t* payload, std::size_t bytes) = 0;
};

}  // namespace spinner::viewer
