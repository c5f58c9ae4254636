#include "spinner/diagrams/simulator/explicit_euler_integrator.h"

namespace spinner::systems {

void ExplicitEulerIntegrator::DoFixedStep(double h, double t_new) {
  EvalDerivativesAtContext(&xdot_);
  context().SetTime(t_new);
  context().get_mutable_continuous_state_vector() += h * xdot_;
}

}  // namespace spinner::systems
