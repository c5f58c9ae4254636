#pragma once
/// @file
/// SplicedTrajectory: what a receding-horizon planner commits -- the trajectory flown so far
/// up to a splice time, and a new one from there on.
///
/// @code
///   segments s_0 .. s_n with start times t_1 < ... < t_n (the splice times)
///   Eval(t) = s_i.Eval(t)   for t in [t_i, t_{i+1})   (t_0 = -inf, t_{n+1} = +inf)
///   start_time() = s_0.start_time(),   end_time() = s_n.end_time()
/// @endcode
/// Splice(committed, next, t_s, t_keep) makes the committed trajectory `next` from t_s on and
/// keeps of `committed` only the segments that are still in use at or after t_keep (the
/// planner passes the current time: the source never evaluates the past again). So however
/// many times a flight replans, a SplicedTrajectory holds a handful of segments: those between
/// now and the last splice.
///
/// Continuity is the splicer's business: a planner that starts `next` from committed's
/// position, velocity, acceleration (and jerk) at t_s makes the spliced reference C2 (C3) there;
/// Splice does not check it (the planner's tests do). Every segment's own hold (trajectory.h)
/// applies inside its interval.
///
/// Eval never allocates; the constructor and Splice do (a vector of a few shared pointers).

#include <memory>
#include <vector>

#include "spinner/systems/planning/trajectory.h"

namespace spinner::systems::planning {

class SplicedTrajectory final : public Trajectory {
 public:
  /// One segment: `first` alone. @throws std::invalid_argument if it is null.
  explicit SplicedTrajectory(std::shared_ptr<const Trajectory> first);

  /// `committed` until splice_time_s, `next` from it on, dropping the segments of committed
  /// that end before keep_from_s (file comment; a committed SplicedTrajectory is flattened).
  /// @throws std::invalid_argument for a null trajectory, a non-finite time, keep_from_s >
  /// splice_time_s, or a splice_time_s not after the last splice of committed.
  static std::shared_ptr<const SplicedTrajectory> Splice(const std::shared_ptr<const Trajectory>& committed,
                                                         std::shared_ptr<const Trajectory> next,
                                                         double splice_time_s, double keep_from_s);

  double start_time() const override { return segments_.front()->start_time(); }
  double end_time() const override { return segments_.back()->end_time(); }
  /// As the file comment. @throws std::invalid_argument if t is NaN.
  FlatOutput Eval(double t) const override;

  int num_segments() const { return static_cast<int>(segments_.size()); }
  /// The time from which segment i is used (-infinity for segment 0).
  double segment_start(int i) const { return starts_.at(static_cast<std::size_t>(i)); }
  const Trajectory& segment(int i) const { return *segments_.at(static_cast<std::size_t>(i)); }

 private:
  SplicedTrajectory() = default;
  std::vector<std::shared_ptr<const Trajectory>> segments_;
  std::vector<double> starts_;  // starts_[0] = -inf
};

}  // namespace spinner::systems::planning
