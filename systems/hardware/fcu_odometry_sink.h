#pragma once
/// @file
/// FcuOdometrySink: the flight stack's estimate to the flight controller as MAVLink ODOMETRY
/// (for the FCU's log and its own failsafes), at rate_hz.
///
/// @code
///   estimate [13] p_WB, q_WB (w,x,y,z), v_W, w_B --> [FcuOdometrySink] ~~> (ODOMETRY)
/// @endcode
/// MAVLink's frames are NED (local) and FRD (body); ours are z-up W and FLU-like B (z along
/// the thrust). The conversion is the rotation by pi about x, F = diag(1, -1, -1), for both:
/// @code
///   p_NED = F p_W,   q_NED_FRD = F q_WB F  (as rotations),   v_FRD = F R_WB^T v_W,   w_FRD = F w_B
/// @endcode
/// frame_id MAV_FRAME_LOCAL_NED (1), child_frame_id MAV_FRAME_BODY_FRD (12): the velocity is
/// in the body frame, as the message defines it. Covariances are unknown: their first element
/// is NaN (MAVLink's "unknown"). estimator_type MAV_ESTIMATOR_TYPE_LIDAR (7); time_usec the
/// context time in us. A non-finite estimate is not sent (counted in skipped()).

#include <atomic>
#include <cstdint>
#include <memory>

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/hardware/mavlink_link.h"

namespace spinner::systems::hardware {

struct FcuOdometrySinkParams {
  double rate_hz = 50.0;
};

class FcuOdometrySink final : public LeafSystem {
 public:
  /// Throws std::invalid_argument naming a bad rate or a null link.
  FcuOdometrySink(std::shared_ptr<MavlinkLink> link, const FcuOdometrySinkParams& params = {});

  const InputPort& get_estimate_input_port() const { return get_input_port(0); }
  /// The message the publish sends for this context (finite input).
  Odometry MakeOdometry(const Context& context) const;
  std::uint64_t skipped() const { return skipped_.load(); }

 private:
  std::shared_ptr<MavlinkLink> link_;
  FcuOdometrySinkParams params_;
  mutable std::atomic<std::uint64_t> skipped_{0};
};

}  // namespace spinner::systems::hardware
