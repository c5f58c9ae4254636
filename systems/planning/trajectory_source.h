#pragma once
/// @file
/// TrajectorySource: the block that turns a Trajectory into what the controllers track.
///
/// @code
///                      +------------------+
///                      |                  |---> reference [9]: p_ref m, v_ref m/s, a_ref m/s^2 (W)
///                      | TrajectorySource |
///                      |                  |---> horizon (abstract ReferenceHorizon):
///                      +------------------+       N + 1 points at t + k dt, k = 0..N
/// @endcode
/// No state. Without an input (the default) both outputs are functions of the context time t
/// alone (OutputDependence::kStateOnly), cached per context as any output. With
/// TrajectorySourceParams::trajectory_input, the block has an abstract input `trajectory`
/// (TrajectoryHandle, trajectory.h) -- a planner's committed trajectory, which may change at
/// any time -- and evaluates that one (the constructor's `trajectory` while the handle is
/// null); its outputs then depend on the input. A planner that splices its trajectories
/// (spliced_trajectory.h) makes the reference continuous across a change. At t:
/// @code
///   reference = [p; v; a] of trajectory.Eval(t)
///   horizon.dt_s = dt
///   horizon.points[k] = CalcReferencePoint(trajectory.Eval(t_k), model, t_k),
///                       t_k = t + k dt (a product, not a running sum)
/// @endcode
/// so past either end of the trajectory the horizon holds its end point at rest (the hold
/// of trajectory.h). The horizon's vector has its N + 1 points from construction (the
/// port's model value); computing either output allocates nothing (tested).

#include <memory>

#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/planning/flatness.h"
#include "spinner/systems/planning/reference.h"
#include "spinner/systems/planning/trajectory.h"
#include "spinner/vehicle/vehicle_model.h"

namespace spinner::systems::planning {

struct TrajectorySourceParams {
  int horizon_steps = 20;      ///< N: the horizon has N + 1 points
  double horizon_dt_s = 0.05;  ///< dt between points
  /// Declare the `trajectory` input (file comment).
  bool trajectory_input = false;
};

class TrajectorySource final : public LeafSystem {
 public:
  /// The flatness map uses `model`'s m, g and D. @throws std::invalid_argument
  /// "TrajectorySource: <what> ..." if trajectory is null, horizon_steps < 1 or horizon_dt_s is
  /// not positive and finite; as vehicle::ValidateVehicleModel for `model`.
  TrajectorySource(std::shared_ptr<const Trajectory> trajectory, const vehicle::VehicleModel& model,
                   const TrajectorySourceParams& params = {});

  const Trajectory& trajectory() const { return *trajectory_; }
  const vehicle::VehicleModel& model() const { return model_; }
  const TrajectorySourceParams& params() const { return params_; }
  int horizon_steps() const { return params_.horizon_steps; }
  double horizon_dt_s() const { return params_.horizon_dt_s; }

  const OutputPort& get_reference_output_port() const { return get_output_port(0); }
  const OutputPort& get_horizon_output_port() const { return get_output_port(1); }
  /// @throws std::logic_error without TrajectorySourceParams::trajectory_input.
  const InputPort& get_trajectory_input_port() const;

 private:
  void CalcReference(const Context& context, Eigen::VectorXd* y) const;
  void CalcHorizon(const Context& context, ReferenceHorizon* horizon) const;
  // The trajectory in force in `context`: the input's, or the constructor's.
  const Trajectory& Active(const Context& context) const;

  std::shared_ptr<const Trajectory> trajectory_;
  vehicle::VehicleModel model_;
  TrajectorySourceParams params_;
};

}  // namespace spinner::systems::planning
