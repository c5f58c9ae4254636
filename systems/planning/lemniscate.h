#pragma once
/// @file
/// Lemniscate: the figure eight of the paper's trajectory-tracking experiment (Section
/// "Trajectory Tracking Performance", Fig. 5): 6.0 m along x, 3.0 m along y, 0.6 m along
/// z, peak speed 2.0 m/s.
///
/// Shape: a Gerono-type figure eight through the centre c, parametrized by a phase theta,
/// with A = L_x / 2, B = L_y / 2, C = L_z / 2 (L = extents_m):
/// @code
///   p(theta) = c + (A sin theta,  B sin 2 theta,  C sin theta)
/// @endcode
/// x and z run once per lap (z rises with x: the figure is tilted about y), y twice; over a
/// lap x, y, z span exactly [c - L/2, c + L/2]. The crossing point is the centre, passed
/// at theta = k pi.
///
/// Rate: theta_dot(t) = Omega r(t), with r ramping up from 0 to 1 over the ramp time T_r by
/// the C^3 smoothstep of degree 7, s(tau) = 35 tau^4 - 84 tau^5 + 70 tau^6 - 20 tau^7
/// (s', s'', s''' vanish at tau = 0 and 1, so theta_dot..theta^(4), hence velocity..snap,
/// are continuous), held at 1, and ramping down by 1 - s:
/// @code
///   t0 = start_time_s,  t1 = t0 + T_r,  t2 = t1 + (2 pi laps - Omega T_r) / Omega,  t3 = t2 + T_r
///   [t0, t1]: theta = Omega T_r S(tau),                     tau = (t - t0) / T_r
///   [t1, t2]: theta = Omega T_r / 2 + Omega (t - t1)
///   [t2, t3]: theta = theta(t2) + Omega T_r (tau - S(tau)), tau = (t - t2) / T_r
///   S(tau) = integral of s = 7 tau^5 - 14 tau^6 + 10 tau^7 - 5/2 tau^8,  S(1) = 1/2
/// @endcode
/// Each ramp covers Omega T_r / 2 of phase, so the whole flight covers exactly 2 pi laps:
/// it starts and ends at rest at the centre (theta = 0 and 2 pi laps), and end_time() = t3.
/// Outside [t0, t3] it is held at the centre at rest (trajectory.h). The constant-rate
/// interval [t1, t2] -- the evaluation window of the paper's RMS error -- covers
/// laps - Omega T_r / (2 pi) laps; the lap period at constant rate is 2 pi / Omega.
///
/// Omega: the speed is |v| = |dp/dtheta| theta_dot, and with u = cos^2 theta
/// @code
///   |dp/dtheta|^2 = (A^2 + C^2) u + 4 B^2 (2 u - 1)^2,
/// @endcode
/// convex in u on [0, 1], so its maximum is at an end: u = 1 (theta = k pi, the centre
/// crossings) gives A^2 + C^2 + 4 B^2 >= 4 B^2 (u = 0). Hence exactly
/// @code
///   Omega = peak_speed_m_s / sqrt(A^2 + C^2 + 4 B^2)     (0.47023 rad/s, lap 13.362 s by default)
/// @endcode
/// in closed form instead of a numerical maximization (the tests confirm it by a dense scan
/// refined by golden section to 1e-10). The peak is reached at every centre crossing of the
/// constant-rate part (theta = pi, 2 pi, ... with the defaults); in the ramps theta_dot <
/// Omega, so no point of the trajectory is faster than peak_speed_m_s.
///
/// Derivatives: with w_i = d^i theta / dt^i and P_i = d^i p / dtheta^i (analytic), Faa di
/// Bruno gives
/// @code
///   v    = P1 w1
///   a    = P2 w1^2 + P1 w2
///   jerk = P3 w1^3 + 3 P2 w1 w2 + P1 w3
///   snap = P4 w1^4 + 6 P3 w1^2 w2 + P2 (3 w2^2 + 4 w1 w3) + P1 w4
/// @endcode
/// with, in the ramp-up, w1 = Omega s, w2 = Omega s' / T_r, w3 = Omega s'' / T_r^2,
/// w4 = Omega s''' / T_r^3 (signs flipped in the ramp-down; w2..w4 = 0 at constant rate).

#include <Eigen/Core>

#include "spinner/systems/planning/trajectory.h"

namespace spinner::systems::planning {

struct LemniscateParams {
  Eigen::Vector3d centre_m{0.0, 0.0, 1.2};   ///< c, W
  Eigen::Vector3d extents_m{6.0, 3.0, 0.6};  ///< L: full widths along x, y, z
  double peak_speed_m_s = 2.0;               ///< the maximum speed, reached at constant rate
  int laps = 2;                              ///< figure eights flown, ramps included
  double ramp_time_s = 3.0;                  ///< T_r, each of the ramp-up and ramp-down
  double start_time_s = 0.0;                 ///< t0
};

/// Throws std::invalid_argument "LemniscateParams: <field> must be ..., got <value>" unless
/// every value is finite, centre_m finite, extents_m >= 0 with one of them positive,
/// peak_speed_m_s > 0, laps >= 1, ramp_time_s > 0 and the ramps fit in the laps
/// (Omega ramp_time_s <= 2 pi laps, i.e. t2 >= t1).
void ValidateLemniscateParams(const LemniscateParams& params);

class Lemniscate final : public Trajectory {
 public:
  /// @throws std::invalid_argument as ValidateLemniscateParams.
  explicit Lemniscate(const LemniscateParams& params = {});

  const LemniscateParams& params() const { return params_; }
  double start_time() const override { return params_.start_time_s; }
  double end_time() const override { return t3_; }
  /// The flat outputs at t (file comment). @throws std::invalid_argument if t is NaN.
  FlatOutput Eval(double t) const override;

  /// Omega, rad/s, the constant phase rate.
  double angular_rate_rad_s() const { return omega_; }
  /// 2 pi / Omega, s: the duration of one figure eight at constant rate.
  double lap_period_s() const;
  /// max over theta of |dp/dtheta| = sqrt(A^2 + C^2 + 4 B^2), m/rad.
  double max_path_speed_m_per_rad() const { return max_dp_dtheta_; }
  /// [t1, t2]: the constant-rate interval (the RMS evaluation window).
  double constant_rate_start_time_s() const { return t1_; }
  double constant_rate_end_time_s() const { return t2_; }

  /// The phase and its first four time derivatives at t (w0 = theta, w1..w4).
  struct Phase {
    double theta = 0, w1 = 0, w2 = 0, w3 = 0, w4 = 0;
  };
  Phase EvalPhase(double t) const;
  /// The point of the figure at phase theta (no time law).
  Eigen::Vector3d PositionAtPhase(double theta) const;

 private:
  LemniscateParams params_;
  Eigen::Vector3d half_;  // A, B, C
  double omega_ = 0, max_dp_dtheta_ = 0;
  double t1_ = 0, t2_ = 0, t3_ = 0;
  double theta2_ = 0;  // theta(t2)
};

}  // namespace spinner::systems::planning
