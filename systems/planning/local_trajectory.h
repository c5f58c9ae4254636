#pragma once
/// @file
/// LocalTrajectoryOptimizer: the receding-horizon planner's back end -- a MINCO trajectory
/// (optimization/minco.h) from the committed state along the front end's path to the local
/// goal, kept out of the inflated occupancy and within the vehicle's limits.
///
/// Input: the head state (p, v, a and, for minimum snap, j: what the committed trajectory
/// has at the splice time, so the new one continues it C^{s-1}), the search path `guide`
/// (PathSearch: start .. goal through free voxel centres) and the indices `kept` of its
/// line-of-sight shortcut (PathSearch::ShortcutPath). The tail is at rest at the goal, so
/// every committed trajectory ends stopped at a point that was free when it was planned.
///
/// @code
///  waypoints  the shortcut's points, each segment longer than waypoint_spacing_m split into
///             equal parts; piece i follows the guide between the shortcut points around it
///  times      T_i = L_i / v_cruise (>= min_piece_duration_s), the first piece + the time to
///             reach v_cruise from the head's speed along it, the last + v_cruise / a_max
///  round r = 0 .. max_rounds-1:
///    solve the MINCO (head, rest tail, waypoints Q, times T)
///    sample it every check_step_m / v_max seconds: a sample p(t_k) is in collision if it is
///      inflated-occupied (OccupancyMap::IsOccupiedInflated) and farther than
///      start_escape_radius_m from the start
///    collisions: each colliding sample gets an attractor, the nearest point of its piece's
///      part of the guide (free by construction). With p(t) = b(t) + sum_j phi_j(t) q_j (the
///      MINCO is linear in its waypoints; b: zero waypoints, phi_j: the unit response of
///      waypoint j, the same on the three axes), the waypoints minimize
///          lambda sum_j |q_j - q_j^prev|^2 + w sum_c |p(t_c) - g_c|^2        (w / lambda =
///      collision_weight), over every attractor found so far: a linear least-squares problem,
///      n x n for n waypoints, three right-hand sides -- the distance penalty of EGO-Planner
///      (a trajectory point inside an obstacle is pulled along its way out, towards the
///      collision-free search path) solved exactly rather than by gradient steps. A piece that
///      collided in an earlier round is split instead, at its middle colliding sample's
///      attractor (a new waypoint on the guide), and its two halves take 1.25 x its time (a
///      turn that pulling could not clear is too tight for its speed).
///    no collision: the limits -- |v| <= v_max, |a| <= a_max, tilt atan(|a_xy| / (g + a_z)) <=
///      max_tilt, thrust |a + g e_z| <= f_max (the rotors' collective thrust over the mass) --
///      at the samples; exceeded by the factor k = max(|v| / v_max, sqrt(|a| / a_max),
///      sqrt(tilt / max_tilt), sqrt((|a + g e_z| - g) / (f_max - g))): every T_i *=
///      clamp(k, 1.05, 2), next round; else done (kOk)
/// @endcode
/// Out of rounds: kCollision or kLimits (the last solution stays in minco() for inspection;
/// a planner must not commit it).
///
/// MakeBrakingTrajectory: one MINCO piece from the head to rest at p + v T / 2 over
/// T = 1.875 |v| / a_brake (>= 0.5 s): the stop the planner commits when no plan is found.
/// From a head with zero acceleration and jerk this is the symmetric stop -- velocity
/// decreasing monotonically, no overshoot, peak deceleration 1.875 |v| / T = a_brake (a
/// rest-to-rest minimum-jerk or -snap profile's peak) -- over 0.94 |v|^2 / a_brake, against
/// |v|^2 / (2 a_brake) for a constant deceleration.
///
/// Allocation: the workspace vectors grow to the largest problem and are reused; Minco::Reset
/// allocates when the number of pieces changes.

#include <vector>

#include <Eigen/Core>

#include "spinner/optimization/minco.h"
#include "spinner/systems/mapping/occupancy_map.h"

namespace spinner::systems::planning {

struct LocalTrajectoryParams {
  int order = 4;                        ///< 3: minimum jerk (head p, v, a), 4: minimum snap (+ j)
  double cruise_velocity_m_s = 1.5;     ///< > 0
  double max_velocity_m_s = 2.0;        ///< >= cruise
  double max_acceleration_m_s2 = 3.0;   ///< > 0
  double max_tilt_deg = 35.0;           ///< (0, 80]
  double gravity_m_s2 = 9.81;           ///< > 0
  /// |a + g e_z| <= this: the collective thrust per unit mass the rotors can give (0: no limit).
  double max_thrust_acceleration_m_s2 = 0.0;
  double waypoint_spacing_m = 2.0;      ///< > 0
  double min_piece_duration_s = 0.2;    ///< > 0
  double check_step_m = 0.05;           ///< > 0
  double start_escape_radius_m = 0.4;   ///< >= 0, as PathSearchParams's
  double collision_weight = 1e3;        ///< > 0
  int max_rounds = 10;                  ///< >= 1
  int max_waypoints = 40;               ///< >= 1
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

class LocalTrajectoryOptimizer {
 public:
  enum class Status { kOk, kCollision, kLimits };
  struct Result {
    Status status = Status::kCollision;
    int rounds = 0;
    int waypoints = 0;      ///< intermediate waypoints of the final MINCO
    double duration_s = 0;  ///< its total duration
    double max_speed_m_s = 0, max_acceleration_m_s2 = 0, max_tilt_deg = 0, max_thrust_acceleration_m_s2 = 0;
  };

  /// Throws std::invalid_argument naming the bad field.
  explicit LocalTrajectoryOptimizer(const LocalTrajectoryParams& params = {});

  const LocalTrajectoryParams& params() const { return params_; }

  /// Plans (file comment). head is 3 x order; guide has >= 2 points; kept has >= 2 strictly
  /// increasing indices into guide, from 0 to guide.size() - 1. Throws std::invalid_argument
  /// for malformed input (naming it).
  Result Optimize(const mapping::OccupancyMap& map, const Eigen::Ref<const Eigen::Matrix3Xd>& head,
                  const std::vector<Eigen::Vector3d>& guide, const std::vector<int>& kept);

  /// The last Optimize's MINCO (local time from 0).
  const optimization::Minco& minco() const { return minco_; }

  static const char* StatusName(Status status);

 private:
  struct Piece {
    int guide_begin, guide_end;  // the guide's points [begin, end] this piece follows
  };
  struct Attractor {
    int piece;
    double tau;  // local time / T_piece
    Eigen::Vector3d target;
  };
  void Solve(const Eigen::Ref<const Eigen::Matrix3Xd>& head);
  Eigen::Vector3d NearestOnGuide(const std::vector<Eigen::Vector3d>& guide, const Piece& piece,
                                 const Eigen::Vector3d& p) const;
  void FitWaypoints(const Eigen::Ref<const Eigen::Matrix3Xd>& head);

  LocalTrajectoryParams params_;
  optimization::Minco minco_;
  optimization::Minco basis_;
  std::vector<Piece> pieces_;
  std::vector<Attractor> attractors_;
  std::vector<int> collided_;  // per piece: rounds it collided in
  Eigen::Matrix3Xd waypoints_;
  Eigen::VectorXd durations_;
  Eigen::Matrix3Xd tail_;
};

/// The braking stop of the file comment, as a solved MINCO of one piece (local time from 0).
/// head is 3 x order. Throws std::invalid_argument for a non-positive or non-finite a_brake.
optimization::Minco MakeBrakingTrajectory(const Eigen::Ref<const Eigen::Matrix3Xd>& head, double brake_m_s2);

}  // namespace spinner::systems::planning
