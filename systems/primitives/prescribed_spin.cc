#include "spinner/systems/primitives/prescribed_spin.h"

#include <cmath>
#include <stdexcept>

namespace spinner::systems {

PrescribedSpin::PrescribedSpin(const PrescribedSpinParams& params) : params_(params) {
  const PrescribedSpinParams& p = params_;
  if (!p.p0_m.allFinite() || !p.v0_m_s.allFinite() || !std::isfinite(p.yaw0_rad) || !std::isfinite(p.yaw_rate_rad_s) ||
      !std::isfinite(p.roll_rad) || !std::isfinite(p.pitch_rad)) {
    throw std::invalid_argument("PrescribedSpin: every parameter must be finite");
  }
  DeclareVectorOutputPort("pose", 7, &PrescribedSpin::CalcPoseOutput, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("velocity", 6, &PrescribedSpin::CalcVelocity, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("acceleration", 6, &PrescribedSpin::CalcAcceleration, OutputDependence::kStateOnly);
}

Eigen::Isometry3d PrescribedSpin::CalcPose(double t) const {
  const PrescribedSpinParams& p = params_;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = (Eigen::AngleAxisd(p.yaw0_rad + p.yaw_rate_rad_s * t, Eigen::Vector3d::UnitZ()) *
                Eigen::AngleAxisd(p.pitch_rad, Eigen::Vector3d::UnitY()) *
                Eigen::AngleAxisd(p.roll_rad, Eigen::Vector3d::UnitX()))
                   .toRotationMatrix();
  X.translation() = p.p0_m + p.v0_m_s * t;
  return X;
}

void PrescribedSpin::CalcPoseOutput(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::Isometry3d X = CalcPose(context.get_time());
  const Eigen::Quaterniond q(X.linear());
  y->resize(7);
  *y << X.translation(), q.w(), q.x(), q.y(), q.z();
}

void PrescribedSpin::CalcVelocity(const Context&, Eigen::VectorXd* y) const {
  y->resize(6);
  *y << 0.0, 0.0, params_.yaw_rate_rad_s, params_.v0_m_s;
}

void PrescribedSpin::CalcAcceleration(const Context&, Eigen::VectorXd* y) const { y->setZero(6); }

}  // namespace spinner::systems
