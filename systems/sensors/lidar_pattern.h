#pragma once
/// @file
/// The Lidar's scan pattern, internal to systems/sensors (lidar.cc and lidar_pattern.cc):
/// the pulse phases in 64-bit fixed point and the chunk size in which the pattern is computed,
/// so that a single beam direction (Lidar::CalcBeamDirection) has the very bits of the frame's.

#include <cstdint>

namespace spinner::systems::internal {

/// Pulses per chunk: the pattern and the casts are computed this many at a time.
constexpr int kLidarChunk = 256;

/// A fraction of a turn per pulse as a 64-bit fixed-point increment.
std::uint64_t TurnIncrement(double turns_per_pulse);

}  // namespace spinner::systems::internal
