#include "spinner/systems/sensors/despun_platform.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Geometry>

namespace spinner::systems {
namespace {

Eigen::Vector3d BodyAxisZ(const Eigen::VectorXd& pose) {
  return Eigen::Quaterniond(pose[3], pose[4], pose[5], pose[6]).normalized() * Eigen::Vector3d::UnitZ();
}

}  // namespace

DespunPlatform::DespunPlatform() {
  DeclareContinuousState(Eigen::VectorXd::Zero(1), 0, 0, 1);
  DeclareVectorInputPort("pose", 7);
  DeclareVectorInputPort("velocity", 6);
  DeclareVectorInputPort("acceleration", 6);
  DeclareVectorOutputPort("pose", 7, &DespunPlatform::CalcPose);
  DeclareVectorOutputPort("velocity", 6, &DespunPlatform::CalcVelocity);
  DeclareVectorOutputPort("acceleration", 6, &DespunPlatform::CalcAcceleration);
  DeclareVectorOutputPort("encoder", 2, &DespunPlatform::CalcEncoder);
}

double DespunPlatform::angle(const Context& context) const {
  ValidateContext(context);
  return context.get_continuous_state_vector()[0];
}

void DespunPlatform::set_angle(Context* context, double psi_rad) const {
  ValidateContext(*context);
  if (!std::isfinite(psi_rad)) {
    throw std::invalid_argument("DespunPlatform::set_angle: psi_rad must be finite");
  }
  context->get_mutable_continuous_state_vector()[0] = psi_rad;
}

void DespunPlatform::CalcPose(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& pose = get_input_port(0).Eval(context);
  const double psi = context.get_continuous_state_vector()[0];
  const Eigen::Quaterniond q_WP = Eigen::Quaterniond(pose[3], pose[4], pose[5], pose[6]).normalized() *
                                  Eigen::Quaterniond(Eigen::AngleAxisd(-psi, Eigen::Vector3d::UnitZ()));
  y->resize(7);
  *y << pose.head<3>(), q_WP.w(), q_WP.x(), q_WP.y(), q_WP.z();
}

void DespunPlatform::CalcVelocity(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::Vector3d z = BodyAxisZ(get_input_port(0).Eval(context));
  const Eigen::VectorXd& velocity = get_input_port(1).Eval(context);
  const Eigen::Vector3d w = velocity.head<3>();
  y->resize(6);
  *y << w - z.dot(w) * z, velocity.tail<3>();
}

void DespunPlatform::CalcAcceleration(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::Vector3d z = BodyAxisZ(get_input_port(0).Eval(context));
  const Eigen::Vector3d w = get_input_port(1).Eval(context).head<3>();
  const Eigen::VectorXd& acceleration = get_input_port(2).Eval(context);
  const Eigen::Vector3d alpha = acceleration.head<3>();
  y->resize(6);
  *y << alpha - z.dot(alpha) * z - z.dot(w) * w.cross(z), acceleration.tail<3>();
}

void DespunPlatform::CalcEncoder(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::Vector3d z = BodyAxisZ(get_input_port(0).Eval(context));
  y->resize(2);
  *y << context.get_continuous_state_vector()[0], z.dot(get_input_port(1).Eval(context).head<3>());
}

void DespunPlatform::DoCalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const {
  const Eigen::Vector3d z = BodyAxisZ(get_input_port(0).Eval(context));
  derivatives->get_mutable_vector()[0] = z.dot(get_input_port(1).Eval(context).head<3>());
}

}  // namespace spinner::systems
