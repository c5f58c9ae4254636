#include "spinner/systems/controllers/thrust_to_rpm.h"

namespace spinner::systems {

ThrustToRpm::ThrustToRpm(const vehicle::VehicleModel& model) : model_(model) {
  vehicle::ValidateVehicleModel(model_);
  DeclareVectorInputPort("thrusts", 3);
  DeclareVectorOutputPort("rpm_cmd", 3, &ThrustToRpm::CalcRpm);
}

void ThrustToRpm::CalcRpm(const Context& context, Eigen::VectorXd* y) const {
  *y = model_.CalcRpmForThrusts(get_thrusts_input_port().Eval(context));
}

}  // namespace spinner::systems
