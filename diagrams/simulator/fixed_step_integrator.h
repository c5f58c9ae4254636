#pragma once
/// @file
/// FixedStepIntegrator: the shared step logic of explicit fixed-step methods.
///
/// Steps of size h, except that a step is shortened (or stretched by up to 1%)
/// to land exactly on the target time, so events never fall inside a step.
/// After each step: witness crossings are located on the step's cubic Hermite
/// interpolant (two extra derivative evaluations per step, only when the
/// system has witnesses), then the system's state projection is applied.

#include <Eigen/Core>

#include "spinner/diagrams/simulator/integrator.h"

namespace spinner::systems {

class FixedStepIntegrator : public Integrator {
 public:
  double step_size() const { return step_; }

 protected:
  /// Throws unless step_size is positive and finite.
  explicit FixedStepIntegrator(double step_size);
  /// Advances the context by h from (t, x) to (t_new, x_new); t_new is given
  /// so that the last step lands exactly.
  virtual void DoFixedStep(double h, double t_new) = 0;

 private:
  void DoInitialize() final;
  double DoStep(double t_target) final;
  /// Method workspace (the subclass's own DoInitialize).
  virtual void DoInitializeMethod() {}
  double step_;
  Eigen::VectorXd x0_, x1_, f0_, f1_, g0_;
};

}  // namespace spinner::systems
