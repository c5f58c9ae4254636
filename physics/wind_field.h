#pragma once
/// @file
/// WindField: the air's velocity at the vehicle -- a constant wind, plus a fan
/// jet switched on at a given time, plus Dryden turbulence (seeded).
///
/// @code
///                        +-----------+
///   position [3] m, W -->| WindField |--> wind [3] m/s, W
///                        +-----------+
/// @endcode
/// The output depends on time and on the input (direct feedthrough); there is
/// no state. Connect the plant's `position` output to `position` and `wind` to
/// the plant's `wind` input (no algebraic loop: the position is state-only).
/// Everything is a smooth function of (t, p) except the jet's switch-on when
/// rise_time_s = 0, so variable-step integrators need no events.
///
/// Fan jet: a round turbulent jet from a fan at `position_m` blowing along
/// `direction` (Pope, Turbulent Flows, ch. 5: self-similar far field, centre-
/// line speed ~ 1/x, Gaussian profile spreading linearly). With x the distance
/// along the axis and r from it,
///   U_c(x) = U_ref sqrt(x_ref^2 + x_c^2) / sqrt(x^2 + x_c^2),  x_c = B d
///   r_h(x) = sqrt((S x)^2 + (d/2)^2)            (half-width at half speed)
///   U(x, r) = s(t) U_c(x) exp(-ln 2 (r / r_h)^2) along `direction`, x > 0
/// B = 5.8 (decay constant), S = 0.094 (spreading rate), d the fan diameter;
/// x_c blends the potential core (U_c ~ const for x << B d) into the far field
/// (U_c ~ 1/x) smoothly, and U_c(x_ref) = U_ref exactly (the paper's gust test:
/// 4.8 m/s at 1.2 m). Behind the fan (x <= 0) there is no jet. The switch-on
/// s(t) rises from 0 at on_time_s to 1 at on_time_s + rise_time_s as the C^1
/// smoothstep 3 tau^2 - 2 tau^3 (a fan spinning up and its jet arriving).
///
/// Dryden turbulence (MIL-F-8785C; Hoblit, Gust Loads on Aircraft): components
/// along the convection direction e_u (the constant wind's horizontal direction,
/// or x_W in calm air), e_v = z_W x e_u and e_w = z_W, with the one-sided
/// spectra in temporal frequency w for convection speed V
///   Phi_u(w) = sigma_u^2 (2 L_u / (pi V)) / (1 + (L_u w / V)^2)
///   Phi_v(w) = sigma_v^2 (L_v / (pi V)) (1 + 3 (L_v w / V)^2) / (1 + (L_v w / V)^2)^2
/// (Phi_w like Phi_v with sigma_w, L_w), i.e. autocorrelations
/// R_u(tau) = sigma_u^2 exp(-V tau / L_u) and R_v(tau) = sigma_v^2 (1 - V tau / (2 L_v))
/// exp(-V tau / L_v). Realised as a sum of N cosines per component (Shinozuka's
/// spectral representation): frequencies w_k drawn (seeded) in N log-spaced bins
/// over [1e-3, 1e3] V / L, amplitudes a_k = sqrt(2 Phi(w_k) dw_k) scaled so that
/// sum a_k^2 / 2 = sigma^2 exactly, phases uniform; the field is frozen and
/// convected past the vehicle (Taylor): it is evaluated at t - (p . e_u) / V.
/// One seed gives one realisation; its time averages converge to the spectra.

#include <cstdint>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::physics {

struct FanJetParams {
  bool enabled = false;
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  ///< fan centre, W
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();  ///< jet axis, W (normalized)
  double diameter_m = 0.5;
  double reference_distance_m = 1.2;   ///< x_ref
  double reference_speed_m_s = 4.8;    ///< U_ref, centreline speed at x_ref
  double on_time_s = 0.0;
  double rise_time_s = 1.0;
  double decay_constant = 5.8;         ///< B
  double spreading_rate = 0.094;       ///< S
};

struct DrydenParams {
  bool enabled = false;
  Eigen::Vector3d sigma_m_s{0.5, 0.5, 0.3};          ///< sigma_u, sigma_v, sigma_w
  Eigen::Vector3d length_scale_m{50.0, 25.0, 5.0};   ///< L_u, L_v, L_w
  double convection_speed_m_s = 2.0;                 ///< V
  int num_modes = 100;                               ///< cosines per component
};

struct WindFieldParams {
  Eigen::Vector3d constant_m_s = Eigen::Vector3d::Zero();
  FanJetParams jet;
  DrydenParams dryden;
};

/// Throws std::invalid_argument naming the field for non-finite values, a
/// zero jet direction, non-positive diameter, reference distance, decay
/// constant, spreading rate, sigma, length scales, convection speed or
/// num_modes < 1, a negative reference speed or rise time.
void ValidateWindFieldParams(const WindFieldParams& params);

class WindField final : public systems::LeafSystem {
 public:
  WindField(const WindFieldParams& params, std::uint64_t seed);

  const WindFieldParams& params() const { return params_; }
  const systems::InputPort& get_position_input_port() const { return get_input_port(0); }
  const systems::OutputPort& get_wind_output_port() const { return get_output_port(0); }

  /// The wind at time t and position p_W: constant + jet + turbulence.
  Eigen::Vector3d CalcWind(double t, const Eigen::Vector3d& p_W) const;
  Eigen::Vector3d CalcJet(double t, const Eigen::Vector3d& p_W) const;
  Eigen::Vector3d CalcTurbulence(double t, const Eigen::Vector3d& p_W) const;
  /// The turbulence frame: columns e_u, e_v, e_w (W).
  const Eigen::Matrix3d& turbulence_axes() const { return axes_; }

 private:
  struct Mode {
    double omega, amplitude, phase;
  };
  void CalcOutput(const systems::Context& context, Eigen::VectorXd* y) const;

  WindFieldParams params_;
  Eigen::Matrix3d axes_ = Eigen::Matrix3d::Identity();
  std::vector<Mode> modes_[3];
};

}  // namespace spinner::physics
