#include "spinner/diagrams/simulator/fixed_step_integrator.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::systems {

FixedStepIntegrator::FixedStepIntegrator(double step_size) : step_(step_size) {
  if (!(std::isfinite(step_size) && step_size > 0.0)) {
    throw std::invalid_argument("fixed-step integrator: the step size must be positive and finite, got " +
                                std::to_string(step_size));
  }
}

void FixedStepIntegrator::DoInitialize() {
  const int n = num_states();
  const int nw = witnesses() != nullptr ? witnesses()->size() : 0;
  x0_.resize(nw > 0 ? n : 0);
  f0_.resize(nw > 0 ? n : 0);
  f1_.resize(nw > 0 ? n : 0);
  x1_.resize(nw > 0 ? n : 0);
  g0_.resize(nw);
  DoInitializeMethod();
}

double FixedStepIntegrator::DoStep(double t_target) {
  const double t = context().get_time();
  const double remaining = t_target - t;
  const bool last = remaining <= 1.01 * step_;
  const double h = last ? remaining : step_;
  const double t_new = last ? t_target : t + h;
  if (num_states() == 0) {
    context().SetTime(t_new);
    return t_new;
  }
  const bool watch = g0_.size() > 0;
  if (watch) {
    EvalWitnesses(&g0_);
    x0_ = context().get_continuous_state_vector();
    EvalDerivativesAtContext(&f0_);
  }
  DoFixedStep(h, t_new);
  if (watch) {
    EvalDerivativesAtContext(&f1_);
    x1_ = context().get_continuous_state_vector();  // the search overwrites the context
    if (LocateWitnessCrossing(t, x0_, f0_, t_new, x1_, f1_, g0_)) {
      ApplyProjection();
      return context().get_time();
    }
  }
  ApplyProjection();
  return t_new;
}

}  // namespace spinner::systems
