#include "spinner/systems/hardware/fcu_odometry_sink.h"
#include "spinner/vehicle/body_state.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/Geometry>

namespace spinner::systems::hardware {

using vehicle::BodyState;

FcuOdometrySink::FcuOdometrySink(std::shared_ptr<MavlinkLink> link, const FcuOdometrySinkParams& params)
    : link_(std::move(link)), params_(params) {
  if (link_ == nullptr) throw std::invalid_argument("FcuOdometrySink: link is null");
  if (!(std::isfinite(params_.rate_hz) && params_.rate_hz > 0.0)) {
    throw std::invalid_argument("FcuOdometrySink: parameter rate_hz must be positive, got " +
                                std::to_string(params_.rate_hz));
  }
  DeclareVectorInputPort("estimate", BodyState::kSize);
  DeclarePeriodicPublishEvent(1.0 / params_.rate_hz, 0.0, [this](const Context& context) {
    if (!get_input_port(0).Eval(context).allFinite()) {
      ++skipped_;
      return;
    }
    link_->Send(MakeOdometry(context));
  });
}

Odometry FcuOdometrySink::MakeOdometry(const Context& context) const {
  const Eigen::VectorXd& x = get_input_port(0).Eval(context);
  const Eigen::Matrix3d F = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  const Eigen::Quaterniond q_WB = BodyState::Attitude(x).normalized();
  const Eigen::Matrix3d R_WB = q_WB.toRotationMatrix();
  const Eigen::Vector3d p = F * BodyState::Position(x);
  const Eigen::Quaterniond q(Eigen::Matrix3d(F * R_WB * F));
  const Eigen::Vector3d v = F * (R_WB.transpose() * BodyState::Velocity(x));
  const Eigen::Vector3d w = F * BodyState::AngularVelocity(x);
  Odometry m;
  m.time_usec = static_cast<std::uint64_t>(std::llround(std::max(0.0, context.get_time()) * 1e6));
  m.x = static_cast<float>(p.x()), m.y = static_cast<float>(p.y()), m.z = static_cast<float>(p.z());
  m.q = {static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()), static_cast<float>(q.z())};
  m.vx = static_cast<float>(v.x()), m.vy = static_cast<float>(v.y()), m.vz = static_cast<float>(v.z());
  m.rollspeed = static_cast<float>(w.x()), m.pitchspeed = static_cast<float>(w.y());
  m.yawspeed = static_cast<float>(w.z());
  m.pose_covariance[0] = m.velocity_covariance[0] = std::numeric_limits<float>::quiet_NaN();
  m.frame_id = 1;         // MAV_FRAME_LOCAL_NED
  m.child_frame_id = 12;  // MAV_FRAME_BODY_FRD
  m.estimator_type = 7;   // MAV_ESTIMATOR_TYPE_LIDAR
  return m;
}

}  // namespace spinner::systems::hardware
