#pragma once
/// @file
/// MassSpringDamper: a point mass on a linear spring and damper.
///
///   m x'' + c x' + k x = f
///
/// @code
///              +------------------+
///   f [1] N -->| MassSpringDamper |--> state [2] (x m, v m/s)
///              +------------------+
/// @endcode
/// Continuous state q = x, v = x' (nq = 1, nv = 1). The output depends on the
/// state only. `CalcFreeResponse` gives the closed-form unforced solution,
/// against which integrators and the example are checked.

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::physics {

struct MassSpringDamperParams {
  double mass_kg = 1.0;
  double stiffness_n_m = 1.0;
  double damping_n_s_m = 0.0;
  double x0_m = 0.0;
  double v0_m_s = 0.0;
};

class MassSpringDamper final : public systems::LeafSystem {
 public:
  /// Throws std::invalid_argument unless mass > 0, stiffness >= 0, damping >= 0
  /// and all values are finite.
  explicit MassSpringDamper(const MassSpringDamperParams& params);

  const MassSpringDamperParams& params() const { return params_; }
  double natural_frequency_rad_s() const;
  double damping_ratio() const;

  /// The closed-form unforced state [x, v] at time t from (x0, v0) at t = 0,
  /// for the underdamped, critically damped and overdamped cases.
  Eigen::Vector2d CalcFreeResponse(double t) const;

 private:
  void DoCalcTimeDerivatives(const systems::Context& context,
                             systems::ContinuousState* derivatives) const override;
  void CalcState(const systems::Context& context, Eigen::VectorXd* y) const;

  MassSpringDamperParams params_;
};

}  // namespace spinner::physics
