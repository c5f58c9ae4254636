#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"

namespace spinner::systems {

void RungeKutta4Integrator::DoInitializeMethod() {
  const int n = num_states();
  x0_.resize(n);
  k1_.resize(n);
  k2_.resize(n);
  k3_.resize(n);
  k4_.resize(n);
  x_.resize(n);
}

void RungeKutta4Integrator::DoFixedStep(double h, double t_new) {
  const double t = context().get_time();
  x0_ = context().get_continuous_state_vector();
  EvalDerivativesAtContext(&k1_);
  x_ = x0_ + (0.5 * h) * k1_;
  EvalDerivatives(t + 0.5 * h, x_, &k2_);
  x_ = x0_ + (0.5 * h) * k2_;
  EvalDerivatives(t + 0.5 * h, x_, &k3_);
  x_ = x0_ + h * k3_;
  EvalDerivatives(t_new, x_, &k4_);
  x_ = x0_ + (h / 6.0) * (k1_ + 2.0 * k2_ + 2.0 * k3_ + k4_);
  context().SetTime(t_new);
  context().get_mutable_continuous_state_vector() = x_;
}

}  // namespace spinner::systems
