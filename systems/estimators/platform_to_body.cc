#include "spinner/systems/estimators/platform_to_body.h"

#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "spinner/vehicle/body_state.h"

namespace spinner::systems::estimators {

using vehicle::BodyState;

PlatformToBody::PlatformToBody() {
  DeclareVectorInputPort("platform_state", BodyState::kSize);
  DeclareVectorInputPort("encoder", 2);
  DeclareVectorOutputPort("state", BodyState::kSize, &PlatformToBody::CalcState);
}

Eigen::VectorXd PlatformToBody::Convert(const Eigen::Ref<const Eigen::VectorXd>& x_P, double psi,
                                        double psi_dot) {
  if (x_P.size() != BodyState::kSize) {
    throw std::invalid_argument("PlatformToBody::Convert: platform_state must have " +
                                std::to_string(BodyState::kSize) + " entries, got " + std::to_string(x_P.size()));
  }
  const Eigen::AngleAxisd R_PB(psi, Eigen::Vector3d::UnitZ());
  Eigen::VectorXd x_B = x_P;
  BodyState::SetAttitude(x_B, BodyState::Attitude(x_P).normalized() * Eigen::Quaterniond(R_PB));
  BodyState::AngularVelocity(x_B) =
      R_PB.inverse() * BodyState::AngularVelocity(x_P) + psi_dot * Eigen::Vector3d::UnitZ();
  return x_B;
}

void PlatformToBody::CalcState(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& encoder = get_input_port(1).Eval(context);
  *y = Convert(get_input_port(0).Eval(context), encoder[0], encoder[1]);
}

}  // namespace spinner::systems::estimators
