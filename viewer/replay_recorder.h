#pragma once
/// @file
/// ReplayRecorder: a flight's records at their rates (docs/replay.md), encoded once and handed
/// to every sink (a ReplayWriter, a live stream, both).
///
/// The recorder is told what the flight has when it has it; it keeps the rates:
/// @code
///   Record*(r) for a rated layer (poses, horizon, lio_map, occupancy):
///     if r.t >= next[layer] - 1e-9:        next[layer] = (floor(r.t / period + 1e-6) + 1) period
///       encode r into the recorder's buffer; sink->Write(layer, buffer) for every sink
///   period: 1 / pose_rate_hz, 1 / horizon_rate_hz, map_period_s (lio_map and occupancy each)
///   frames and plans: every one
/// @endcode
/// so a record is made at the first call at or after each multiple of the period (times on
/// the grid k period when the caller's calls fall on it). Due(layer, t) says whether a record
/// would be taken, so that a caller builds one only then. Frames are decimated by the caller
/// with FrameStride (an even stride through the frame, to frame_points points, an even number).
///
/// One thread: the recorder is not thread-safe. The encode buffer is reused; after the first
/// records of each size, recording allocates nothing but what the sinks do.

#include <array>
#include <cstdint>
#include <vector>

#include "spinner/viewer/record_sink.h"
#include "spinner/viewer/replay_records.h"

namespace spinner::viewer {

/// The flight configuration's replay.* keys.
struct ReplayParams {
  bool enabled = true;           ///< false: no replay/ folder
  double pose_rate_hz = 100.0;   ///< in (0, 10000]
  double horizon_rate_hz = 20.0; ///< in (0, 10000]
  int frame_points = 2000;       ///< the frame's point budget, in [2, 1000000]
  double map_period_s = 1.0;     ///< lio_map and occupancy, in (0, 3600]
  int plan_samples = 40;         ///< samples a plan, in [2, 100000]
};

/// Throws std::invalid_argument "ReplayParams: <field> ..." naming the first bad field.
void ValidateReplayParams(const ReplayParams& params);

/// The indices of `budget` points evenly through a frame of `n` (floor(k n / m), k < m, with m
/// = min(n, budget) rounded down to an even number), into `indices` (its capacity reused).
void FrameStride(int n, int budget, std::vector<int>* indices);

class ReplayRecorder {
 public:
  /// @throws std::invalid_argument as ValidateReplayParams, or for a null sink.
  ReplayRecorder(const ReplayParams& params, std::vector<RecordSink*> sinks);

  const ReplayParams& params() const { return params_; }
  /// Another sink (must outlive the recorder). @throws std::invalid_argument if null.
  void AddSink(RecordSink* sink);

  /// Whether a record of `layer` at `t` would be taken (always for frames and plans).
  bool Due(Layer layer, double t) const;
  /// The period due at `t` passes without a record (the caller had nothing new): the next is
  /// due at the next multiple of the period, as if a record had been taken.
  void Pass(Layer layer, double t);

  void RecordPose(const PoseRecord& r);
  void RecordHorizon(const HorizonRecord& r);
  void RecordFrame(const FrameRecord& r);
  void RecordMap(const MapRecord& r);
  void RecordOccupancy(const OccupancyRecord& r);
  void RecordPlan(const PlanRecord& r);

  /// Records handed to the sinks so far.
  std::uint64_t records(Layer layer) const { return count_[Index(layer)]; }

 private:
  static std::size_t Index(Layer layer) { return static_cast<std::size_t>(layer) - 1; }
  double Period(Layer layer) const;
  bool Take(Layer layer, double t);
  void Send(Layer layer);

  ReplayParams params_;
  std::vector<RecordSink*> sinks_;
  std::array<double, 6> next_{};
  std::array<std::uint64_t, 6> count_{};
  Bytes buffer_;
};

}  // namespace spinner::viewer
