#pragma once
/// @file
/// MincoTrajectory: a solved MINCO minimum-jerk or minimum-snap trajectory (optimization/minco.h)
/// as a Trajectory on the absolute clock, starting at start_time_s.
///
/// @code
///   T_sum = minco.total_duration(),   [start_time(), end_time()] = [t0, t0 + T_sum]
///   t <  t0           position = p(0),      velocity .. snap = 0
///   t0 <= t <= t0+T   position .. snap = p^(0..4)(t - t0)      (p^(r) = 0 for r >= 2s)
///   t >  t0 + T_sum   position = p(T_sum),  velocity .. snap = 0
/// @endcode
/// The holds are those of trajectory.h: the end point at rest, whatever the MINCO's boundary
/// states. With a rest head and tail (the factory's, and the default of any waypoint flight)
/// the holds continue p, v, a (and jerk for s = 4) continuously; the derivatives of order s
/// and above generally jump to zero at either end (a minimum-jerk trajectory ends with
/// nonzero jerk). If the MINCO was solved with a moving tail (nonzero v or a), the hold after
/// t0 + T_sum still stops dead at p(T_sum): velocity and acceleration jump to zero there. A
/// caller that wants to keep flying must append another trajectory rather than rely on the
/// hold; likewise for a moving head before t0.
///
/// Eval never allocates and never throws for a finite t (NaN throws std::invalid_argument).
/// The constructor copies the Minco (it allocates; Eval does not).
///
/// MakeMincoTrajectory is the waypoint-flight convenience: trapezoidal time allocation
/// (optimization/time_allocation.h) over the straight segments between N >= 2 waypoints, then
/// a MINCO through them from rest to rest.

#include <memory>

#include <Eigen/Core>

#include "spinner/optimization/minco.h"
#include "spinner/optimization/time_allocation.h"
#include "spinner/systems/planning/trajectory.h"

namespace spinner::systems::planning {

class MincoTrajectory final : public Trajectory {
 public:
  /// @throws std::invalid_argument "MincoTrajectory: ..." if minco is not solved or
  /// start_time_s is not finite.
  explicit MincoTrajectory(const optimization::Minco& minco, double start_time_s = 0.0);

  const optimization::Minco& minco() const { return minco_; }
  double start_time() const override { return start_time_; }
  double end_time() const override { return end_time_; }
  /// As the file comment. @throws std::invalid_argument if t is NaN.
  FlatOutput Eval(double t) const override;

 private:
  optimization::Minco minco_;
  double start_time_ = 0.0;
  double end_time_ = 0.0;
};

struct MincoTrajectoryOptions {
  int order = 3;               ///< 3: minimum jerk, 4: minimum snap
  double start_time_s = 0.0;   ///< t0 on the absolute clock
  /// v_max, a_max and the scale of the durations (see time_allocation.h for what they bound).
  optimization::TrapezoidalTimeAllocationOptions time_allocation;
};

/// A rest-to-rest MINCO through the columns of waypoints (N >= 2, start and end included),
/// timed by TrapezoidalTimeAllocation. @throws std::invalid_argument naming the bad option
/// (order, start_time_s, time_allocation field) or waypoint.
std::unique_ptr<MincoTrajectory> MakeMincoTrajectory(
    const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints, const MincoTrajectoryOptions& options);

}  // namespace spinner::systems::planning
