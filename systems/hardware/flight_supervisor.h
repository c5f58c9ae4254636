#pragma once
/// @file
/// FlightSupervisor: how a hardware flight ends -- on the ground, not in the air. It reads the
/// FCU link's health and the flight stack's estimate, and switches the stack's reference from
/// the mission to a landing, then says when to cut the motors.
///
/// @code
///   link_health [4] (FcuLinkHealth) --> +------------------+--> trajectory (TrajectoryHandle): null (the
///   estimate [13] p_WB, q_WB, v_W, w_B -> | FlightSupervisor |      stack's own mission), then the landing
///                                       +------------------+--> cut [1]: 1 once the motors must stop
///                                                            --> status [kStatusSize] (below)
/// @endcode
/// A periodic unrestricted update at rate_hz; `age` is link_health's (the time since the last
/// valid FCU frame, +inf before the first), t the context time:
/// @code
///   kWaiting (no frame yet):  a frame arrived                        -> kFlying
///                             t > first_frame_timeout_s              -> kCut (kNoFirstFrame)
///   kFlying:                  age > cut_after_s                      -> kCut (kLinkLost)
///                             age > hold_s                           -> kLanding (kLinkLost)
///                             land_requested() (an operator's signal) -> kLanding (kLandRequested)
///                             t >= mission_end_s                     -> kLanding (kMissionEnd)
///                             (a gap shorter than hold_s: fly on, the last commands and estimate)
///   kLanding:                 age > cut_after_s                      -> kCut (kLinkLost)
///                             on the ground for ground_settle_s      -> kCut (kLanded)
///                             t >= descent end + ground_settle_s and
///                               at rest within end_tolerance_m       -> kCut (kLanded)
///                             t > descent end + landing_timeout_s    -> kCut (kLandingTimeout)
///   any mode but kCut:        a non-finite estimate                  -> kCut (kBadEstimate)
/// @endcode
/// The landing starts from the estimate p at that moment: a rest-to-rest minimum-jerk MINCO
/// (minco_trajectory.h) straight down to (p.x, p.y, touchdown_z_m - below_ground_m), timed by
/// the trapezoid at descent_speed_m_s and descent_accel_m_s2 scaled by 1.875, which keeps the
/// one piece's peak speed and acceleration within those two (time_allocation.h) -- aimed a
/// little below the resting height, so that the feet meet the ground near the end of the
/// braking, slowly, and stay pressed on it. On the ground
/// means |z - touchdown_z_m| <= ground_tolerance_m and |v_z| <= ground_speed_m_s (estimated),
/// the speed bound below the descent's last centimetres (about 0.1 m/s at the defaults), so
/// that the cut comes after the touchdown, not just before it. Once the descent's reference
/// has rested below the ground for ground_settle_s, a vehicle at rest (|v_z| <= ground_speed_m_s)
/// within end_tolerance_m of touchdown_z_m is down whatever a few centimetres of estimation
/// error say: it is cut then rather than left pushing on the ground with its rotors spinning
/// (which, spinning on its feet, can tip it over).
/// touchdown_z_m is the estimated height of the vehicle's origin resting on the ground (the
/// ground's height in the map frame plus the landing gear's).
///
/// `cut` is 1 from the update that enters kCut; on_cut (if any) then runs once with the time
/// and the cause -- the application stops there (e.g. RealtimeExecutor::Stop, whose safe state
/// sends the motors' stop). `trajectory` stays null (TrajectorySource flies its own) until the
/// landing, then carries it with version 1.
///
/// status: [mode, landing cause, cut cause, landing start s, cut s, landing duration s] (the
/// enums' values; times -1 until they happen).

#include <functional>
#include <limits>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems::hardware {

enum class FlightMode { kWaiting = 0, kFlying = 1, kLanding = 2, kCut = 3 };
enum class FlightEndCause {
  kNone = 0, kMissionEnd, kLinkLost, kNoFirstFrame, kLanded, kLandingTimeout, kBadEstimate, kLandRequested
};
/// "none", "mission end", "link lost", "no first frame", "landed", "landing timeout", "bad estimate",
/// "land requested".
const char* to_string(FlightEndCause cause);

struct FlightSupervisorParams {
  double rate_hz = 100.0;
  double mission_end_s = std::numeric_limits<double>::infinity();  ///< land at this time (inf: never)
  double hold_s = 0.5;                 ///< a link gap up to this long: keep flying
  double cut_after_s = 2.0;            ///< no FCU frame this long: cut, wherever the vehicle is
  double first_frame_timeout_s = 2.0;  ///< no first FCU frame by this time: cut
  double touchdown_z_m = 0.0;          ///< the estimated z of the origin resting on the ground
  double descent_speed_m_s = 0.4;
  double descent_accel_m_s2 = 0.5;
  double below_ground_m = 0.05;
  double ground_tolerance_m = 0.04;
  double ground_speed_m_s = 0.05;
  double ground_settle_s = 0.3;
  double end_tolerance_m = 0.25;
  double landing_timeout_s = 2.0;  ///< after the descent's end: not on the ground by then, cut
  /// Throws std::invalid_argument naming the field: rates, bounds and speeds positive and finite
  /// (mission_end_s may be +inf, below_ground_m >= 0), hold_s < cut_after_s, touchdown_z_m finite,
/// ground_settle_s < landing_timeout_s.
  void Validate() const;
};

class FlightSupervisor final : public LeafSystem {
 public:
  static constexpr int kMode = 0, kLandingCause = 1, kCutCause = 2, kLandingStart = 3, kCutTime = 4,
                       kLandingDuration = 5, kStatusSize = 6;
  using CutCallback = std::function<void(double time_s, FlightEndCause cause)>;
  /// Polled at each update while flying: true lands (kLandRequested). Called on the thread that
  /// runs the update, so it must be thread-safe against whoever sets it (an atomic flag).
  using LandRequest = std::function<bool()>;

  /// Throws as FlightSupervisorParams::Validate.
  explicit FlightSupervisor(const FlightSupervisorParams& params, CutCallback on_cut = nullptr,
                            LandRequest land_requested = nullptr);

  const FlightSupervisorParams& params() const { return params_; }
  const InputPort& get_link_health_input_port() const { return get_input_port(0); }
  const InputPort& get_estimate_input_port() const { return get_input_port(1); }
  const OutputPort& get_trajectory_output_port() const { return get_output_port(0); }
  const OutputPort& get_cut_output_port() const { return get_output_port(1); }
  const OutputPort& get_status_output_port() const { return get_output_port(2); }

 private:
  void Update(const Context& context, State* state) const;

  FlightSupervisorParams params_;
  CutCallback on_cut_;
  LandRequest land_requested_;
};

}  // namespace spinner::systems::hardware
