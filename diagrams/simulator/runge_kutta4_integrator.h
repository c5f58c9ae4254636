#pragma once
/// @file
/// The classical 4th-order Runge-Kutta method with a fixed step (name "rk4").
/// Global error O(h^4): halving h divides it by ~16. Four derivative
/// evaluations per step.

#include <Eigen/Core>

#include "spinner/diagrams/simulator/fixed_step_integrator.h"

namespace spinner::systems {

class RungeKutta4Integrator final : public FixedStepIntegrator {
 public:
  explicit RungeKutta4Integrator(double step_size) : FixedStepIntegrator(step_size) {}
  std::string name() const override { return "rk4"; }

 private:
  void DoInitializeMethod() override;
  void DoFixedStep(double h, double t_new) override;
  Eigen::VectorXd x0_, k1_, k2_, k3_, k4_, x_;
};

}  // namespace spinner::systems
