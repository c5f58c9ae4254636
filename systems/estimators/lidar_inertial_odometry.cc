#include "spinner/systems/estimators/lidar_inertial_odometry.h"

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/sensors/point_cloud.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::systems::estimators {

using vehicle::BodyState;

namespace {

// Discrete state: the state output [BodyState::kSize], health [kHealthSize], biases [6].
constexpr int kState = 0, kHealth = kState + BodyState::kSize, kBiases = kHealth + kHealthSize, kSize = kBiases + 6;

}  // namespace

struct LidarInertialOdometry::Workspace {
  explicit Workspace(const LioParams& p) : filter(std::make_unique<LioFilter>(p)) {}
  Workspace(const Workspace& other) : Workspace(other.filter->params()) {}
  Workspace& operator=(const Workspace&) { return *this; }
  std::unique_ptr<LioFilter> filter;
  RegisteredFrameHandle registered;  // the last processed frame in W, made on first read
};

LidarInertialOdometry::LidarInertialOdometry(const LidarInertialOdometryParams& params) : params_(params) {
  const auto& p = params_;
  if (!(std::isfinite(p.update_rate_hz) && p.update_rate_hz > 0.0)) {
    throw std::invalid_argument("LidarInertialOdometry: parameter update_rate_hz must be positive, got " +
                                std::to_string(p.update_rate_hz));
  }
  if (!(std::isfinite(p.update_offset_s) && p.update_offset_s >= 0.0)) {
    throw std::invalid_argument("LidarInertialOdometry: parameter update_offset_s must be >= 0");
  }
  if (!p.p_BI_m.allFinite() || !(std::abs(p.q_BI.norm() - 1.0) < 1e-6)) {
    throw std::invalid_argument("LidarInertialOdometry: parameters q_BI (unit) and p_BI_m (finite) are not a mount");
  }
  params_.q_BI.normalize();
  if (p.initial_state.size() != 0) {
    if (p.initial_state.size() != BodyState::kSize || !p.initial_state.allFinite() ||
        !(std::abs(BodyState::QuaternionCoeffs(p.initial_state).norm() - 1.0) < 1e-6)) {
      throw std::invalid_argument(
          "LidarInertialOdometry: parameter initial_state must be a finite [13] state with a unit quaternion (size " +
          std::to_string(p.initial_state.size()) + ")");
    }
  }
  DeclareVectorInputPort("imu_stamped", 7);
  DeclareAbstractInputPort("point_cloud", Value<PointCloud>(PointCloud{}));
  DeclareVectorOutputPort("state", BodyState::kSize, &LidarInertialOdometry::CalcState, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("health", kHealthSize, &LidarInertialOdometry::CalcHealth, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("biases", 6, &LidarInertialOdometry::CalcBiases, OutputDependence::kStateOnly);
  DeclareAbstractOutputPort("registered_frame", &LidarInertialOdometry::CalcRegisteredFrame, RegisteredFrameHandle(),
                            OutputDependence::kStateOnly);
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(kSize);
  if (p.initial_state.size() == BodyState::kSize) {
    x0.segment<BodyState::kSize>(kState) = p.initial_state;
  } else {
    x0.segment<3>(kState) = p.filter.rest_position_W;
    x0[kState + 3] = 1.0;
  }
  x0[kHealth + kHealthFrameIndex] = -1.0;
  DeclareDiscreteState(x0);
  workspace_ = DeclareScratch(Workspace(params_.filter));  // validates the filter's params
  DeclarePeriodicDiscreteUpdateEvent(1.0 / p.update_rate_hz, p.update_offset_s, &LidarInertialOdometry::Update);
}

const LioFilter& LidarInertialOdometry::filter(const Context& context) const {
  return *context.get_mutable_scratch<Workspace>(workspace_).filter;
}

NominalState LidarInertialOdometry::ImuStateFromBody(const Eigen::Ref<const Eigen::VectorXd>& x) const {
  const Eigen::Quaterniond q_WB = BodyState::Attitude(x).normalized();
  const Eigen::Vector3d r_W = q_WB * params_.p_BI_m;
  const Eigen::Vector3d w_W = q_WB * BodyState::AngularVelocity(x);
  NominalState s;
  s.q_WI = q_WB * params_.q_BI;
  s.p_W = BodyState::Position(x) + r_W;
  s.v_W = BodyState::Velocity(x) + w_W.cross(r_W);
  return s;
}

void LidarInertialOdometry::Update(const Context& context, DiscreteValues* next) const {
  Workspace& ws = context.get_mutable_scratch<Workspace>(workspace_);
  LioFilter& f = *ws.filter;
  const Eigen::VectorXd& u = get_input_port(0).Eval(context);
  Eigen::VectorXd& y = next->get_mutable_vector(0);
  if (std::isfinite(u[0])) {
    ImuSample sample;
    sample.t = u[0];
    sample.gyro = u.segment<3>(1);
    sample.accel = u.segment<3>(4);
    if (!f.initialized() && params_.initial_state.size() == BodyState::kSize) {
      f.InitializeKnownPose(ImuStateFromBody(params_.initial_state), sample);
    } else {
      f.AddImu(sample);
    }
  }
  if (!f.initialized()) return;
  const PointCloud& cloud = get_input_port(1).Eval<PointCloud>(context);
  if (cloud.frame_index >= 0 && f.CanProcess(cloud)) f.ProcessFrame(cloud);
  // The estimate of B.
  const NominalState& x = f.state();
  const Eigen::Quaterniond q_WB = (x.q_WI * params_.q_BI.conjugate()).normalized();
  const Eigen::Vector3d w_B = params_.q_BI * (f.last_sample().gyro - x.b_g);
  const Eigen::Vector3d r_W = q_WB * params_.p_BI_m;
  auto estimate = y.segment<BodyState::kSize>(kState);
  BodyState::Position(estimate) = x.p_W - r_W;
  BodyState::SetAttitude(estimate, q_WB);
  BodyState::Velocity(estimate) = x.v_W - (q_WB * w_B).cross(r_W);
  BodyState::AngularVelocity(estimate) = w_B;
  const LioFrameStats& s = f.last_frame();
  Eigen::Ref<Eigen::VectorXd> h = y.segment<kHealthSize>(kHealth);
  h[kHealthInitialized] = 1.0;
  h[kHealthFrames] = static_cast<double>(f.frames_processed());
  h[kHealthSkippedFrames] = static_cast<double>(f.frames_skipped());
  h[kHealthFrameIndex] = static_cast<double>(s.frame_index);
  h[kHealthPointsIn] = s.points_in;
  h[kHealthPointsDownsampled] = s.points_downsampled;
  h[kHealthPointsMatched] = s.points_matched;
  h[kHealthIterations] = s.iterations;
  h[kHealthUpdated] = s.updated ? 1.0 : 0.0;
  h[kHealthResidualRms] = s.residual_rms_m;
  h[kHealthDegeneracy] = s.degeneracy;
  h[kHealthWallMs] = s.wall_ms;
  h[kHealthMapPoints] = static_cast<double>(s.map_points);
  h[kHealthMapBytes] = static_cast<double>(s.map_bytes);
  y.segment<3>(kBiases) = x.b_g;
  y.segment<3>(kBiases + 3) = x.b_a;
}

void LidarInertialOdometry::CalcState(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment<BodyState::kSize>(kState);
}

void LidarInertialOdometry::CalcRegisteredFrame(const Context& context, RegisteredFrameHandle* frame) const {
  Workspace& ws = context.get_mutable_scratch<Workspace>(workspace_);
  const LioFilter& f = *ws.filter;
  const std::int64_t index = f.last_mapped_frame_index();
  if (index < 0) {
    frame->reset();
    return;
  }
  if (!ws.registered || ws.registered->frame_index != index) {
    auto r = std::make_shared<RegisteredFrame>();
    r->frame_index = index;
    r->time_s = f.last_mapped_time_s();
    const Eigen::Isometry3d& X_WL = f.last_X_WL();
    r->sensor_origin_W = X_WL.translation();
    const Eigen::Matrix3f R = X_WL.linear().cast<float>();
    const Eigen::Vector3f t = X_WL.translation().cast<float>();
    const PointCloud& cloud = f.last_deskewed();
    r->points_W.reserve(cloud.points.size());
    for (const LidarPoint& p : cloud.points) r->points_W.push_back(R * Eigen::Vector3f(p.x, p.y, p.z) + t);
    ws.registered = std::move(r);
  }
  *frame = ws.registered;
}

void LidarInertialOdometry::CalcHealth(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment<kHealthSize>(kHealth);
}

void LidarInertialOdometry::CalcBiases(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment<6>(kBiases);
}

}  // namespace spinner::systems::estimators
