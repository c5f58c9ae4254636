#pragma once
/// @file
/// PlatformToBody: the estimate of a de-spun sensor platform P (systems/sensors/despun_platform.h)
/// turned into the body B's with the platform's encoder -- what stands between an estimator
/// that rides on P (the LIO on a de-spun Mid-360) and the controllers, which fly B.
///
/// @code
///                                                    +----------------+
///   platform_state [13]  p_WP, q_WP, v_W, w_P (P) -->|                |
///                                                    | PlatformToBody |--> state [13]  p_WB, q_WB, v_W, w_B (B)
///   encoder [2]          psi (rad), psi_dot (rad/s)->|                |
///                                                    +----------------+
/// @endcode
/// Both states have vehicle::BodyState's layout. With the platform's R_BP = R_z(-psi), its origin
/// at B's, and B turning against P at psi_dot about z_B (w_B = R_BP w_P + psi_dot e_z):
/// @code
///   p_WB = p_WP,   q_WB = q_WP q_z(psi)   (R_WB = R_WP R_PB, R_PB = R_z(psi)),
///   v_WB = v_WP,   w_B = R_z(-psi) w_P + psi_dot e_z
/// @endcode
/// The output reads both inputs (direct feedthrough) and nothing else; q_WP is normalized
/// first. It reads the encoder whenever it is evaluated (wired to a DespunPlatform: an ideal
/// encoder, neither sampled nor late), while the platform's estimate is the estimator's held
/// output: so B's yaw in the output is current, where the LIO's held estimate of a spinning
/// sensor lags by up to one update at the spin rate (2.7 deg at 9.3 rad/s and 200 Hz). A "spin
/// vs no spin" comparison of attitude errors should know this. An input that is not finite
/// passes through as it is (the estimate's own health is the estimator's to report).

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems::estimators {

class PlatformToBody final : public LeafSystem {
 public:
  PlatformToBody();

  /// B's state [13] for P's `platform_state` [13] and the encoder's (psi, psi_dot).
  static Eigen::VectorXd Convert(const Eigen::Ref<const Eigen::VectorXd>& platform_state, double psi_rad,
                                 double psi_dot_rad_s);

  const InputPort& get_platform_state_input_port() const { return get_input_port(0); }
  const InputPort& get_encoder_input_port() const { return get_input_port(1); }
  const OutputPort& get_state_output_port() const { return get_output_port(0); }

 private:
  void CalcState(const Context& context, Eigen::VectorXd* y) const;
};

}  // namespace spinner::systems::estimators
