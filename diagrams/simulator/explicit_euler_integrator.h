#pragma once
/// @file
/// Explicit (forward) Euler with a fixed step (name "euler"): first order,
/// one derivative evaluation per step. For tests and comparisons.

#include <Eigen/Core>

#include "spinner/diagrams/simulator/fixed_step_integrator.h"

namespace spinner::systems {

class ExplicitEulerIntegrator final : public FixedStepIntegrator {
 public:
  explicit ExplicitEulerIntegrator(double step_size) : FixedStepIntegrator(step_size) {}
  std::string name() const override { return "euler"; }

 private:
  void DoInitializeMethod() override { xdot_.resize(num_states()); }
  void DoFixedStep(double h, double t_new) override;
  Eigen::VectorXd xdot_;
};

}  // namespace spinner::systems
