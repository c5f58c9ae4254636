#pragma once
/// @file
/// Raw Embree access to a committed Scene, for .cc files only (never include
/// this from a header): the benchmark's bare rtcIntersect1 loop casts into the
/// very BVH the Lidar uses.

#include <embree3/rtcore.h>

#include "spinner/physics/scene.h"

namespace spinner::physics {

/// The committed scene's Embree handle (owned by the Scene).
/// Throws std::logic_error if the scene is not committed.
RTCScene GetEmbreeScene(const Scene& scene);

}  // namespace spinner::physics
