#include "spinner/systems/mapping/onboard_map.h"

#include <chrono>
#include <cmath>
#include <stdexcept>
#include <string>

#include "spinner/systems/estimators/registered_frame.h"

namespace spinner::systems::mapping {

using estimators::RegisteredFrameHandle;

struct OnboardMap::Workspace {
  explicit Workspace(const OccupancyMapParams& p) : map(std::make_shared<OccupancyMap>(p)) {}
  Workspace(const Workspace& other) : Workspace(other.map->params()) {}  // a fresh, empty map
  Workspace& operator=(const Workspace&) { return *this; }
  std::shared_ptr<OccupancyMap> map;
};

OnboardMap::OnboardMap(const OnboardMapParams& params) : params_(params) {
  if (!(std::isfinite(params.update_rate_hz) && params.update_rate_hz > 0.0)) {
    throw std::invalid_argument("OnboardMap: parameter update_rate_hz must be positive, got " +
                                std::to_string(params.update_rate_hz));
  }
  if (!(std::isfinite(params.update_offset_s) && params.update_offset_s >= 0.0)) {
    throw std::invalid_argument("OnboardMap: parameter update_offset_s must be >= 0 and finite");
  }
  DeclareAbstractInputPort("registered_frame", Value<RegisteredFrameHandle>(RegisteredFrameHandle()));
  DeclareAbstractOutputPort("map", &OnboardMap::CalcMap, OccupancyMapHandle(), OutputDependence::kStateOnly);
  DeclareVectorOutputPort("status", kMapStatusSize, &OnboardMap::CalcStatus, OutputDependence::kStateOnly);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(kMapStatusSize);
  x0[kMapLastFrameIndex] = -1.0;
  DeclareDiscreteState(x0);
  workspace_ = DeclareScratch(Workspace(params_.map));  // validates the map's params
  DeclarePeriodicDiscreteUpdateEvent(1.0 / params.update_rate_hz, params.update_offset_s, &OnboardMap::Update);
}

const OccupancyMap& OnboardMap::map(const Context& context) const {
  return *context.get_mutable_scratch<Workspace>(workspace_).map;
}

void OnboardMap::Update(const Context& context, DiscreteValues* next) const {
  const RegisteredFrameHandle& frame = get_input_port(0).Eval<RegisteredFrameHandle>(context);
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  if (!frame || static_cast<double>(frame->frame_index) <= x[kMapLastFrameIndex]) return;
  OccupancyMap& map = *context.get_mutable_scratch<Workspace>(workspace_).map;
  const auto start = std::chrono::steady_clock::now();
  map.Recenter(frame->sensor_origin_W);
  map.InsertFrame(frame->sensor_origin_W, frame->points_W);
  Eigen::VectorXd& y = next->get_mutable_vector(0);
  y[kMapFramesInserted] = x[kMapFramesInserted] + 1.0;
  y[kMapVersion] = static_cast<double>(map.version());
  y[kMapLastFrameIndex] = static_cast<double>(frame->frame_index);
  y[kMapLastInsertMs] = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
}

void OnboardMap::CalcMap(const Context& context, OccupancyMapHandle* handle) const {
  const Workspace& ws = context.get_mutable_scratch<Workspace>(workspace_);
  handle->map = ws.map;
  handle->version = static_cast<std::uint64_t>(context.get_discrete_state(0)[kMapVersion]);
}

void OnboardMap::CalcStatus(const Context& context, Eigen::VectorXd* y) const { *y = context.get_discrete_state(0); }

}  // namespace spinner::systems::mapping
