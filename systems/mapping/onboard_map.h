#pragma once
/// @file
/// OnboardMap: the vehicle's own occupancy map as a block -- built only from what the LIO
/// registered (its de-skewed frames in W and the LiDAR's origin at each), never from the scene.
///
/// @code
///                            +------------+
///   registered_frame ------->| OnboardMap |--> map      OccupancyMapHandle (map, version)
///   (RegisteredFrameHandle)  +------------+--> status [4] frames inserted, version,
///                                                       last frame index, last insert ms
/// @endcode
/// A periodic discrete update at update_rate_hz (default 50 Hz, above the LiDAR's 10 Hz frame
/// rate) reads the registered frame; a frame newer than the last one inserted re-centres the
/// rolling window on the frame's sensor origin and is inserted (OccupancyMap::InsertFrame:
/// free space by ray traversal, a hit at each return). The map lives in a per-context
/// workspace (as the LIO's does: copying a grid of millions of voxels with every state would
/// cost more than the map); the output is a handle to it with the version of its content,
/// which the update advances, so reading the map copies nothing and a reader can tell a new
/// map from the one it read before. The handle's map is updated in place by the next frame:
/// a consumer that needs the old content must copy what it needs. Outputs depend on state only.

#include <cstdint>
#include <memory>

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/mapping/occupancy_map.h"

namespace spinner::systems::mapping {

/// What the `map` port carries. `map` is null before the block's first update.
struct OccupancyMapHandle {
  std::shared_ptr<const OccupancyMap> map;
  std::uint64_t version = 0;  ///< OccupancyMap::version() when the handle was made
};

struct OnboardMapParams {
  OccupancyMapParams map;
  double update_rate_hz = 50.0;
  double update_offset_s = 0.002;  ///< after the LIO's update at the same instant
};

/// status's layout.
enum OnboardMapStatusIndex {
  kMapFramesInserted = 0,
  kMapVersion,
  kMapLastFrameIndex,  ///< -1 before the first
  kMapLastInsertMs,    ///< wall time of the last insertion
  kMapStatusSize
};

class OnboardMap final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming the parameter (OccupancyMap's, or a bad rate).
  explicit OnboardMap(const OnboardMapParams& params = {});

  const OnboardMapParams& params() const { return params_; }
  const InputPort& get_registered_frame_input_port() const { return get_input_port(0); }
  const OutputPort& get_map_output_port() const { return get_output_port(0); }
  const OutputPort& get_status_output_port() const { return get_output_port(1); }

  /// The map of `context` (this system's context).
  const OccupancyMap& map(const Context& context) const;

  struct Workspace;  // .cc

 private:
  void Update(const Context& context, DiscreteValues* next) const;
  void CalcMap(const Context& context, OccupancyMapHandle* handle) const;
  void CalcStatus(const Context& context, Eigen::VectorXd* y) const;

  OnboardMapParams params_;
  int workspace_ = -1;
};

}  // namespace spinner::systems::mapping
