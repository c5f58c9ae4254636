#pragma once
/// @file
/// Trajectory: a reference path for the vehicle's centre of mass as a function of time, with
/// the derivatives that differential flatness needs. Implementations:
/// HoverTrajectory and Lemniscate (lemniscate.h), MincoTrajectory (minco_trajectory.h).
///
/// A trajectory is defined on [start_time(), end_time()]. Before the start it holds the start
/// point at rest, after the end the end point at rest (all derivatives zero), so a source block
/// can preview past either end. Eval never allocates and never throws for a finite t; a NaN t
/// throws std::invalid_argument.

#include <cstdint>
#include <memory>

#include <Eigen/Core>

namespace spinner::systems::planning {

/// The flat outputs of the translational dynamics and their derivatives, all in W.
struct FlatOutput {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< m/s^2
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          ///< m/s^3
  Eigen::Vector3d snap = Eigen::Vector3d::Zero();          ///< m/s^4
};

class Trajectory {
 public:
  virtual ~Trajectory() = default;
  virtual double start_time() const = 0;
  virtual double end_time() const = 0;
  /// The flat outputs at t (held at the ends as the file comment says).
  virtual FlatOutput Eval(double t) const = 0;
};

/// What a trajectory port carries (LocalPlanner -> TrajectorySource): an immutable trajectory,
/// shared, and the count of trajectories its producer committed before it, so a reader can
/// tell a new one from the one it read before. `trajectory` is null until the first.
struct TrajectoryHandle {
  std::shared_ptr<const Trajectory> trajectory;
  std::uint64_t version = 0;
};

}  // namespace spinner::systems::planning
