#pragma once
/// @file
/// HoverTrajectory: a fixed point in W, at rest at any time.
///
/// @code
///   p(t) = position,   v = a = jerk = snap = 0    for every t
/// @endcode
/// Its interval is the single instant [0, 0]; the hold of trajectory.h gives the same point
/// before and after it, so the value is the same at any t. (A zero-length interval rather
/// than [-inf, +inf], so that a study that runs "until end_time() plus a margin" terminates.)

#include <Eigen/Core>

#include "spinner/systems/planning/trajectory.h"

namespace spinner::systems::planning {

class HoverTrajectory final : public Trajectory {
 public:
  /// @throws std::invalid_argument "HoverTrajectory: position_m must be finite, got ..."
  explicit HoverTrajectory(const Eigen::Vector3d& position_m);

  const Eigen::Vector3d& position() const { return position_; }
  double start_time() const override { return 0.0; }
  double end_time() const override { return 0.0; }
  /// The hover point with zero derivatives. @throws std::invalid_argument if t is NaN.
  FlatOutput Eval(double t) const override;

 private:
  Eigen::Vector3d position_;
};

}  // namespace spinner::systems::planning
