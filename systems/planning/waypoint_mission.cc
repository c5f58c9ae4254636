#include "spinner/systems/planning/waypoint_mission.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::systems::planning {

namespace {
void RequirePositive(const char* name, double v) {
  if (!(v > 0) || !std::isfinite(v)) {
    throw std::invalid_argument(std::string("WaypointMission: parameter ") + name + " must be > 0 and finite, got " +
                                std::to_string(v));
  }
}
}  // namespace

WaypointMission::WaypointMission(const WaypointMissionParams& params) : params_(params) {
  if (params.waypoints.cols() < 1) throw std::invalid_argument("WaypointMission: parameter waypoints is empty");
  for (int i = 0; i < params.waypoints.cols(); ++i) {
    if (!params.waypoints.col(i).allFinite()) {
      throw std::invalid_argument("WaypointMission: waypoint " + std::to_string(i) + " is not finite");
    }
  }
  RequirePositive("acceptance_radius_m", params.acceptance_radius_m);
  RequirePositive("final_tolerance_m", params.final_tolerance_m);
  RequirePositive("update_rate_hz", params.update_rate_hz);
  if (!(params.update_offset_s >= 0) || !std::isfinite(params.update_offset_s)) {
    throw std::invalid_argument("WaypointMission: parameter update_offset_s must be >= 0 and finite");
  }
  DeclareVectorInputPort("estimate", 13);
  if (!std::isfinite(params.start_time_s)) throw std::invalid_argument("WaypointMission: parameter start_time_s must be finite");
  DeclareVectorOutputPort("goal", 4, &WaypointMission::CalcGoal, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("status", kMissionStatusSize, &WaypointMission::CalcStatus, OutputDependence::kStateOnly);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(kMissionStatusSize);
  x0[kMissionWaypoints] = static_cast<double>(params.waypoints.cols());
  DeclareDiscreteState(x0);
  DeclarePeriodicDiscreteUpdateEvent(1.0 / params.update_rate_hz, params.update_offset_s, &WaypointMission::Update);
}

void WaypointMission::Update(const Context& context, DiscreteValues* next) const {
  const Eigen::Vector3d p = get_input_port(0).Eval(context).head<3>();
  if (!p.allFinite() || context.get_time() < params_.start_time_s) return;  // not begun, or no estimate yet
  Eigen::VectorXd& x = next->get_mutable_vector(0);
  const int last = static_cast<int>(params_.waypoints.cols()) - 1;
  int index = static_cast<int>(x[kMissionIndex]);
  if (index < last && (p - params_.waypoints.col(index)).norm() <= params_.acceptance_radius_m) ++index;
  x[kMissionIndex] = index;
  if (index == last && (p - params_.waypoints.col(last)).norm() <= params_.final_tolerance_m) {
    x[kMissionReached] = 1.0;
  }
}

void WaypointMission::CalcGoal(const Context& context, Eigen::VectorXd* y) const {
  if (context.get_time() < params_.start_time_s) {
    y->setConstant(NAN);
    return;
  }
  const int index = static_cast<int>(context.get_discrete_state(0)[kMissionIndex]);
  y->head<3>() = params_.waypoints.col(index);
  (*y)[3] = index == params_.waypoints.cols() - 1 ? 1.0 : 0.0;
}

void WaypointMission::CalcStatus(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0);
}

}  // namespace spinner::systems::planning
