#include "spinner/systems/hardware/flight_supervisor.h"

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <utility>

#include "spinner/systems/framework/abstract_value.h"
#include "spinner/systems/framework/state.h"
#include "spinner/systems/hardware/fcu_blocks.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/planning/minco_trajectory.h"
#include "spinner/systems/planning/trajectory.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::systems::hardware {
namespace {

using planning::TrajectoryHandle;
using vehicle::BodyState;

// Discrete state: the status, then the time the vehicle was first seen on the ground (-1: not).
constexpr int kOnGroundSince = FlightSupervisor::kStatusSize, kStateSize = kOnGroundSince + 1;

[[noreturn]] void Invalid(const char* field, const std::string& why, double value) {
  throw std::invalid_argument(std::string("FlightSupervisorParams: ") + field + " " + why + ", got " +
                              std::to_string(value));
}

}  // namespace

const char* to_string(FlightEndCause cause) {
  switch (cause) {
    case FlightEndCause::kNone: return "none";
    case FlightEndCause::kMissionEnd: return "mission end";
    case FlightEndCause::kLinkLost: return "link lost";
    case FlightEndCause::kNoFirstFrame: return "no first frame";
    case FlightEndCause::kLanded: return "landed";
    case FlightEndCause::kLandingTimeout: return "landing timeout";
    case FlightEndCause::kBadEstimate: return "bad estimate";
    case FlightEndCause::kLandRequested: return "land requested";
  }
  return "unknown";
}

void FlightSupervisorParams::Validate() const {
  const std::pair<double, const char*> positive[] = {
      {rate_hz, "rate_hz"}, {hold_s, "hold_s"}, {cut_after_s, "cut_after_s"},
      {first_frame_timeout_s, "first_frame_timeout_s"}, {descent_speed_m_s, "descent_speed_m_s"},
      {descent_accel_m_s2, "descent_accel_m_s2"}, {ground_tolerance_m, "ground_tolerance_m"},
      {ground_speed_m_s, "ground_speed_m_s"}, {ground_settle_s, "ground_settle_s"},
      {end_tolerance_m, "end_tolerance_m"}, {landing_timeout_s, "landing_timeout_s"}};
  for (const auto& [v, name] : positive) {
    if (!(std::isfinite(v) && v > 0.0)) Invalid(name, "must be positive and finite", v);
  }
  if (!(mission_end_s > 0.0) || std::isnan(mission_end_s)) Invalid("mission_end_s", "must be positive (or inf)", mission_end_s);
  if (!(std::isfinite(below_ground_m) && below_ground_m >= 0.0)) Invalid("below_ground_m", "must be >= 0", below_ground_m);
  if (!std::isfinite(touchdown_z_m)) Invalid("touchdown_z_m", "must be finite", touchdown_z_m);
  if (!(hold_s < cut_after_s)) {
    Invalid("hold_s", "must be below cut_after_s (" + std::to_string(cut_after_s) + ")", hold_s);
  }
  if (!(ground_settle_s < landing_timeout_s)) {
    Invalid("ground_settle_s", "must be below landing_timeout_s (" + std::to_string(landing_timeout_s) + ")",
            ground_settle_s);
  }
}

FlightSupervisor::FlightSupervisor(const FlightSupervisorParams& params, CutCallback on_cut,
                                   LandRequest land_requested)
    : params_(params), on_cut_(std::move(on_cut)), land_requested_(std::move(land_requested)) {
  params_.Validate();
  DeclareVectorInputPort("link_health", FcuLinkHealth::kSize);
  DeclareVectorInputPort("estimate", BodyState::kSize);
  DeclareAbstractOutputPort(
      "trajectory", Value<TrajectoryHandle>(TrajectoryHandle()), [](const Context& c, AbstractValue* v) {
        v->get_mutable_value<TrajectoryHandle>() = c.get_abstract_state<TrajectoryHandle>(0);
      },
      OutputDependence::kStateOnly);
  DeclareVectorOutputPort(
      "cut", 1,
      [](const Context& c, Eigen::VectorXd* y) {
        (*y)[0] = c.get_discrete_state(0)[kMode] == static_cast<double>(FlightMode::kCut) ? 1.0 : 0.0;
      },
      OutputDependence::kStateOnly);
  DeclareVectorOutputPort(
      "status", kStatusSize,
      [](const Context& c, Eigen::VectorXd* y) { *y = c.get_discrete_state(0).head(kStatusSize); },
      OutputDependence::kStateOnly);
  Eigen::VectorXd x0 = Eigen::VectorXd::Constant(kStateSize, -1.0);
  x0[kMode] = static_cast<double>(FlightMode::kWaiting);
  x0[kLandingCause] = x0[kCutCause] = static_cast<double>(FlightEndCause::kNone);
  DeclareDiscreteState(x0);
  DeclareAbstractState(TrajectoryHandle());
  DeclarePeriodicUnrestrictedUpdateEvent(1.0 / params_.rate_hz, 0.0, &FlightSupervisor::Update);
}

void FlightSupervisor::Update(const Context& context, State* state) const {
  const FlightSupervisorParams& p = params_;
  Eigen::VectorXd& x = state->get_mutable_discrete_state(0);
  auto mode = static_cast<FlightMode>(static_cast<int>(x[kMode]));
  if (mode == FlightMode::kCut) return;
  const double t = context.get_time();
  const Eigen::VectorXd& health = get_input_port(0).Eval(context);
  const Eigen::VectorXd& estimate = get_input_port(1).Eval(context);
  const bool seen = health[FcuLinkHealth::kFrames] > 0.0;
  const double age = health[FcuLinkHealth::kAge];
  const auto cut = [&](FlightEndCause cause) {
    x[kMode] = static_cast<double>(FlightMode::kCut);
    x[kCutCause] = static_cast<double>(cause);
    x[kCutTime] = t;
    if (on_cut_) on_cut_(t, cause);
  };
  if (!estimate.allFinite()) return cut(FlightEndCause::kBadEstimate);
  if (mode == FlightMode::kWaiting) {
    if (!seen) {
      if (t > p.first_frame_timeout_s) cut(FlightEndCause::kNoFirstFrame);
      return;
    }
    mode = FlightMode::kFlying;
    x[kMode] = static_cast<double>(mode);
  }
  if (age > p.cut_after_s) return cut(FlightEndCause::kLinkLost);
  if (mode == FlightMode::kFlying) {
    FlightEndCause cause = FlightEndCause::kNone;
    if (age > p.hold_s) {
      cause = FlightEndCause::kLinkLost;
    } else if (land_requested_ && land_requested_()) {
      cause = FlightEndCause::kLandRequested;
    } else if (t >= p.mission_end_s) {
      cause = FlightEndCause::kMissionEnd;
    }
    if (cause == FlightEndCause::kNone) return;
    // The descent from here, straight down (the one allocation of a flight, once).
    const Eigen::Vector3d here = BodyState::Position(estimate);
    const Eigen::Vector3d target(here.x(), here.y(), p.touchdown_z_m - p.below_ground_m);
    std::shared_ptr<const planning::Trajectory> landing;
    if (here.z() - target.z() > 1e-3) {
      Eigen::Matrix3Xd waypoints(3, 2);
      waypoints << here, target;
      planning::MincoTrajectoryOptions options;
      options.start_time_s = t;
      options.time_allocation.max_velocity_m_s = p.descent_speed_m_s;
      options.time_allocation.max_acceleration_m_s2 = p.descent_accel_m_s2;
      options.time_allocation.time_scale = 1.875;  // one minimum-jerk piece within both limits
      landing = planning::MakeMincoTrajectory(waypoints, options);
    } else {
      landing = std::make_shared<planning::HoverTrajectory>(target);
    }
    x[kMode] = static_cast<double>(FlightMode::kLanding);
    x[kLandingCause] = static_cast<double>(cause);
    x[kLandingStart] = t;
    x[kLandingDuration] = std::max(0.0, landing->end_time() - t);
    state->get_mutable_abstract_state<TrajectoryHandle>(0) = TrajectoryHandle{std::move(landing), 1};
    return;
  }
  // kLanding.
  const double height = BodyState::Position(estimate).z() - p.touchdown_z_m;
  const bool at_rest = std::abs(BodyState::Velocity(estimate).z()) <= p.ground_speed_m_s;
  const bool on_ground = std::abs(height) <= p.ground_tolerance_m && at_rest;
  if (!on_ground) {
    x[kOnGroundSince] = -1.0;
  } else if (x[kOnGroundSince] < 0.0) {
    x[kOnGroundSince] = t;
  }
  if (on_ground && t - x[kOnGroundSince] >= p.ground_settle_s) return cut(FlightEndCause::kLanded);
  const double after_end = t - (x[kLandingStart] + x[kLandingDuration]);
  if (after_end >= p.ground_settle_s && at_rest && height <= p.end_tolerance_m) return cut(FlightEndCause::kLanded);
  if (after_end > p.landing_timeout_s) cut(FlightEndCause::kLandingTimeout);
}

}  // namespace spinner::systems::hardware
