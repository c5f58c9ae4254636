#include "spinner/systems/planning/trajectory_source.h"

#include <cmath>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace spinner::systems::planning {

TrajectorySource::TrajectorySource(std::shared_ptr<const Trajectory> trajectory,
                                   const vehicle::VehicleModel& model,
                                   const TrajectorySourceParams& params)
    : trajectory_(std::move(trajectory)), model_(model), params_(params) {
  if (trajectory_ == nullptr) throw std::invalid_argument("TrajectorySource: trajectory must not be null");
  if (params_.horizon_steps < 1) {
    std::ostringstream os;
    os << "TrajectorySource: horizon_steps must be >= 1, got " << params_.horizon_steps;
    throw std::invalid_argument(os.str());
  }
  if (!(std::isfinite(params_.horizon_dt_s) && params_.horizon_dt_s > 0.0)) {
    std::ostringstream os;
    os << "TrajectorySource: horizon_dt_s must be positive, got " << params_.horizon_dt_s;
    throw std::invalid_argument(os.str());
  }
  vehicle::ValidateVehicleModel(model_);
  const OutputDependence dependence =
      params_.trajectory_input ? OutputDependence::kInputsAndState : OutputDependence::kStateOnly;
  if (params_.trajectory_input) DeclareAbstractInputPort("trajectory", Value<TrajectoryHandle>(TrajectoryHandle()));
  DeclareVectorOutputPort("reference", 9, &TrajectorySource::CalcReference, dependence);
  ReferenceHorizon model_value;
  model_value.dt_s = params_.horizon_dt_s;
  model_value.points.resize(static_cast<std::size_t>(params_.horizon_steps) + 1);
  DeclareAbstractOutputPort("horizon", &TrajectorySource::CalcHorizon, model_value, dependence);
}

const InputPort& TrajectorySource::get_trajectory_input_port() const {
  if (!params_.trajectory_input) {
    throw std::logic_error("TrajectorySource: no trajectory input (TrajectorySourceParams::trajectory_input is false)");
  }
  return get_input_port(0);
}

const Trajectory& TrajectorySource::Active(const Context& context) const {
  if (!params_.trajectory_input) return *trajectory_;
  const TrajectoryHandle& handle = get_input_port(0).Eval<TrajectoryHandle>(context);
  return handle.trajectory != nullptr ? *handle.trajectory : *trajectory_;
}

void TrajectorySource::CalcReference(const Context& context, Eigen::VectorXd* y) const {
  const FlatOutput flat = Active(context).Eval(context.get_time());
  y->resize(9);  // no-op: the cached value has size 9
  y->segment<3>(0) = flat.position;
  y->segment<3>(3) = flat.velocity;
  y->segment<3>(6) = flat.acceleration;
}

void TrajectorySource::CalcHorizon(const Context& context, ReferenceHorizon* horizon) const {
  const std::size_t n = static_cast<std::size_t>(params_.horizon_steps) + 1;
  if (horizon->points.size() != n) horizon->points.resize(n);  // never after construction
  horizon->dt_s = params_.horizon_dt_s;
  const double t0 = context.get_time();
  const Trajectory& trajectory = Active(context);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) * params_.horizon_dt_s;
    horizon->points[k] = CalcReferencePoint(trajectory.Eval(t), model_, t);
  }
}

}  // namespace spinner::systems::planning
