#include "spinner/systems/planning/minco_trajectory.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::systems::planning {

MincoTrajectory::MincoTrajectory(const optimization::Minco& minco, double start_time_s)
    : minco_(minco), start_time_(start_time_s) {
  if (!minco_.solved())
    throw std::invalid_argument(
        "MincoTrajectory: minco is not solved (call Minco::Generate successfully first)");
  if (!std::isfinite(start_time_s))
    throw std::invalid_argument("MincoTrajectory: start_time_s is " +
                                std::to_string(start_time_s) + "; it must be finite");
  end_time_ = start_time_ + minco_.total_duration();
}

FlatOutput MincoTrajectory::Eval(double t) const {
  if (std::isnan(t)) throw std::invalid_argument("MincoTrajectory::Eval: t is NaN");
  FlatOutput out;
  if (t < start_time_) {
    out.position = minco_.Eval(0.0, 0);
    return out;
  }
  if (t > end_time_) {
    out.position = minco_.Eval(minco_.total_duration(), 0);
    return out;
  }
  const optimization::MincoSample sample = minco_.EvalSample(t - start_time_);
  out.position = sample.position;
  out.velocity = sample.velocity;
  out.acceleration = sample.acceleration;
  out.jerk = sample.jerk;
  out.snap = sample.snap;
  return out;
}

std::unique_ptr<MincoTrajectory> MakeMincoTrajectory(
    const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints, const MincoTrajectoryOptions& options) {
  if (options.order != 3 && options.order != 4)
    throw std::invalid_argument("MakeMincoTrajectory: order is " + std::to_string(options.order) +
                                "; it must be 3 (minimum jerk) or 4 (minimum snap)");
  if (!std::isfinite(options.start_time_s))
    throw std::invalid_argument("MakeMincoTrajectory: start_time_s is " +
                                std::to_string(options.start_time_s) + "; it must be finite");
  const Eigen::VectorXd durations =
      optimization::TrapezoidalTimeAllocation(waypoints, options.time_allocation);
  const int pieces = static_cast<int>(durations.size());
  optimization::Minco minco(options.order, pieces);
  Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, options.order);
  Eigen::Matrix3Xd tail = Eigen::Matrix3Xd::Zero(3, options.order);
  head.col(0) = waypoints.col(0);
  tail.col(0) = waypoints.col(pieces);
  minco.Generate(head, tail, waypoints.middleCols(1, pieces - 1), durations);
  return std::make_unique<MincoTrajectory>(minco, options.start_time_s);
}

}  // namespace spinner::systems::planning
