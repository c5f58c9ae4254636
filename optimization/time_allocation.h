#pragma once
/// @file
/// Trapezoidal time allocation for MINCO trajectories (minco.h).
///
/// Each piece i, from waypoint i to waypoint i+1 at straight-line distance L_i, gets the
/// duration of a rest-to-rest move along that segment under |v| <= v_max, |a| <= a_max:
/// @code
///   L >= v^2 / a  (trapezoid: accelerate, cruise, brake)   T(L) = L / v + v / a
///   L <  v^2 / a  (triangle: v_max never reached)          T(L) = 2 sqrt(L / a)
///   T_i = time_scale * T(L_i)
/// @endcode
/// (the two agree at L = v^2 / a, where T = 2 v / a; T is continuous and increasing in L).
///
/// What this does and does not promise. It is conservative in time: every piece budgets a
/// full stop at both of its waypoints, while a MINCO trajectory flies through intermediate
/// waypoints without stopping, so the allocation is longer than a limit-respecting
/// through-flight needs. It is not a guarantee of the limits: a MINCO piece is not a
/// trapezoid. A single rest-to-rest piece over L in time T peaks at |v| = 1.875 L / T and
/// |a| = 5.774 L / T^2 (minimum jerk; 10 tau^3 - 15 tau^4 + 6 tau^5) or 2.1875 L / T and
/// 7.513 L / T^2 (minimum snap). Since T(L) >= L / v_max and T(L) >= 2 sqrt(L / a_max),
/// time_scale >= 1.875 (jerk) or >= 2.1875 (snap) keeps such a piece within both limits;
/// the default time_scale = 1 does not, and leaves the trade to the caller.

#include <Eigen/Core>

namespace spinner::optimization {

struct TrapezoidalTimeAllocationOptions {
  double max_velocity_m_s = 2.0;       ///< v_max > 0
  double max_acceleration_m_s2 = 2.0;  ///< a_max > 0
  double time_scale = 1.0;             ///< multiplies every duration, > 0
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

/// T(L) of the file comment for one segment length L >= 0 (0 for L = 0). Throws
/// std::invalid_argument for a negative or non-finite L or a non-positive v_max or a_max.
double TrapezoidalDuration(double length_m, double max_velocity_m_s,
                           double max_acceleration_m_s2);

/// Durations of the N - 1 pieces between N >= 2 waypoints (columns, start and end included).
/// Throws std::invalid_argument naming the field or the waypoint index for invalid options,
/// fewer than 2 waypoints, a non-finite entry, or two consecutive coincident waypoints (a
/// piece of zero length would get zero duration, which MINCO rejects).
Eigen::VectorXd TrapezoidalTimeAllocation(const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
                                          const TrapezoidalTimeAllocationOptions& options);

}  // namespace spinner::optimization
