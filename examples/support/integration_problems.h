#pragma once
/// @file
/// The integrator accuracy study's problems (spinner-integrators; integration_problem.h): a
/// harmonic oscillator with its closed form, a torque-free asymmetric rigid body (a Simbody body,
/// with Simbody's own integrators as its peer) and the SPINNER vehicle spinning in hover under
/// its hover controller.

#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "examples/support/integration_problem.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/controllers/hover_controller.h"

namespace spinner::examples {

/// x'' = -w^2 x (a MassSpringDamper, optional damping) from (x0, v0); reference: the closed
/// form. Error: sqrt(dx^2 + (dv / w)^2), m. Scales: the amplitude A (q) and w A (v).
/// Conserved (only if undamped): the energy.
struct OscillatorParams {
  double mass_kg = 1.0;
  double stiffness_n_m = 39.47841760435743;  // (2 pi)^2: 1 Hz
  double damping_n_s_m = 0.0;
  double x0_m = 1.0, v0_m_s = 0.0;
  double duration_s = 10.0;
};
std::unique_ptr<IntegrationProblem> MakeOscillatorProblem(const OscillatorParams& params);

/// A torque-free free rigid body (a SimbodyPlant, no gravity, inputs zero). State
/// [q_WB (w,x,y,z); p_WBo_W; w_WB_W; v_WBo_W]. Error, with s = sign(q . q_ref):
///   sqrt(|q - s q_ref|^2 + |p - p_ref|^2 + (|w - w_ref| / |w_ref|)^2 + |v - v_ref|^2)
/// (the quaternion difference is half the orientation error angle, rad; w relative).
/// Scales: q 1 (unit quaternion, p ~ 1 m), v |w0| (the spin dominates u).
/// Conserved: kinetic energy, angular momentum about Wo in W, linear momentum.
struct RigidBodyParams {
  double mass_kg = 1.15;
  Eigen::Vector3d inertia_kg_m2{5.59e-3, 5.77e-3, 6.05e-3};  ///< principal, about the com
  Eigen::Vector3d rotation_vector0_rad = Eigen::Vector3d::Zero();  ///< initial q_WB (angle-axis)
  Eigen::Vector3d w0_body_rad_s{0.3, -0.2, 9.3};
  Eigen::Vector3d p0_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d v0_m_s = Eigen::Vector3d::Zero();
  double duration_s = 10.0;
};
std::unique_ptr<IntegrationProblem> MakeRigidBodyProblem(const RigidBodyParams& params);

/// "spinner_hover": SPINNER (physics::SpinnerPlant: airframe + three rotors on pins, motor lag,
/// rotor aerodynamics, anti-torque plates, ground) hovering and spinning under the hover
/// controller in still air (examples/support/spinner_hover.h; the diagram has no events, so
/// no integrator restarts). Initial state: SetSpinningHover at (0, 0, altitude_m) with the yaw
/// rate of the plant's quasi-static steady spin (SpinnerPlant::CalcSteadyYawRate: 9.24 rad/s
/// with the default 30 mm plates, fitted to the paper's 9.3), or yaw_rate_rad_s; then, if
/// settle_s > 0, that long a run at rtol 1e-12 so the attitude loop has absorbed the trim
/// mismatch, and t reset to 0.
///
/// State: the diagram's whole continuous state, the plant's Simbody q (airframe quaternion and
/// position, three rotor angles) and u (airframe w_W, v_W, three rotor rates) and the
/// controller's altitude integral. Error: of the airframe only, as the rigid body's,
///   sqrt(|q - s q_ref|^2 + |p - p_ref|^2 + (|w_B - w_B,ref| / w_0)^2 + |v - v_ref|^2),
/// s = sign(q . q_ref), w_B the body rates, w_0 the initial spin rate. The rotor angles (which
/// turn at ~1000 rad/s and nothing depends on) and rotor rates (slaved to the commands by the
/// motor lag) are left out, so is the integral. Scales: q 1, v w_0, z 1. No conserved quantities
/// (thrust, drag and plates do work); no Simbody peer (the loads come from Spinner blocks).
///
/// initial_perturbation (all zero by default: the trimmed state exactly, `seed` unused): the
/// initial state, after the trim and the settling run, is then offset by independent normal
/// draws of standard deviation position_m (each axis of p_W), velocity_m_s (each of v_W),
/// attitude_rad (each component of a body-frame rotation vector: q_WB <- q_WB exp(dtheta)) and
/// rate_rad_s (each of w_B), counter-based normal draws on `seed` (systems/sensors/noise.h: the
/// same on every platform) -- twelve draws in that order whatever the sigmas, so one seed gives the same directions at every size. Rotor
/// angles and speeds and the altitude integral are left at the trim. The reference and every
/// method start from that same perturbed state (CreateInitialContext).
struct HoverPerturbation {
  double position_m = 0.0, velocity_m_s = 0.0, attitude_rad = 0.0, rate_rad_s = 0.0;
  bool any() const { return position_m > 0.0 || velocity_m_s > 0.0 || attitude_rad > 0.0 || rate_rad_s > 0.0; }
};
struct SpinnerHoverParams {
  physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  systems::HoverControllerParams controller;  ///< the gains; vehicle fields come from `vehicle`
  double altitude_m = 1.0;
  bool steady_spin = true;      ///< start at CalcSteadyYawRate()...
  double yaw_rate_rad_s = 9.3;  ///< ...or, if false, at this
  double settle_s = 0.0;
  double duration_s = 5.0;
  HoverPerturbation initial_perturbation;  ///< 1 sigma; zero: the trim exactly
  std::uint64_t seed = 1;                  ///< of the perturbation's draws
};
std::unique_ptr<IntegrationProblem> MakeSpinnerHoverProblem(const SpinnerHoverParams& params);

}  // namespace spinner::examples
