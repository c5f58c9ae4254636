#pragma once
/// @file
/// NmpcModelPlant: the NMPC's own prediction model as a plant, x' = NmpcModel::Dynamics(x, u),
/// for tests that fly the controller against exactly the model it predicts with (no model
/// error: what is left is the solver's and the latency's).
/// @code
///   thrusts [3] N --> [NmpcModelPlant] --> state [13] p, q_WB, v_W, w_B
/// @endcode

#include <Eigen/Core>

#include "spinner/systems/controllers/nmpc_model.h"
#include "spinner/systems/framework/context.h"
#include "spinner/systems/framework/continuous_state.h"
#include "spinner/systems/framework/leaf_system.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::testing {

class NmpcModelPlant final : public systems::LeafSystem {
 public:
  using State13 = vehicle::BodyState::Vector<double>;

  NmpcModelPlant(const systems::NmpcModel& model, const State13& x0) : model_(model) {
    DeclareVectorInputPort("thrusts", 3);
    DeclareContinuousState(x0, 0, 0, systems::NmpcModel::NX);
    DeclareVectorOutputPort("state", systems::NmpcModel::NX, &NmpcModelPlant::CalcState,
                            systems::OutputDependence::kStateOnly);
  }

 private:
  void DoCalcTimeDerivatives(const systems::Context& context,
                             systems::ContinuousState* derivatives) const override {
    const State13 x = context.get_continuous_state_vector();
    const Eigen::Vector3d u = get_input_port(0).Eval(context);
    derivatives->get_mutable_vector() = model_.Dynamics<double>(x, u);
  }
  void CalcState(const systems::Context& context, Eigen::VectorXd* y) const {
    *y = context.get_continuous_state_vector();
  }
  systems::NmpcModel model_;
};

}  // namespace spinner::testing
