#include "spinner/systems/controllers/hover_controller.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>


#include "spinner/vehicle/body_state.h"

namespace spinner::systems {

using vehicle::BodyState;

namespace {

void Check(bool ok, const char* field, const char* rule, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string("HoverControllerParams: ") + field + " must be " +
                                rule + ", got " + std::to_string(value));
  }
}

void Positive(double v, const char* field) {
  Check(std::isfinite(v) && v > 0.0, field, "finite and positive", v);
}

void NonNegative(double v, const char* field) {
  Check(std::isfinite(v) && v >= 0.0, field, "finite and >= 0", v);
}

Eigen::Vector2d SaturateNorm(const Eigen::Vector2d& v, double limit) {
  const double n = v.norm();
  return n > limit ? Eigen::Vector2d(v * (limit / n)) : v;
}

}  // namespace

void ValidateHoverControllerParams(const HoverControllerParams& p) {
  NonNegative(p.position_gain_1_s, "position_gain_1_s");
  NonNegative(p.velocity_gain_1_s, "velocity_gain_1_s");
  Positive(p.max_speed_m_s, "max_speed_m_s");
  NonNegative(p.altitude_gain_1_s, "altitude_gain_1_s");
  NonNegative(p.climb_rate_gain_1_s, "climb_rate_gain_1_s");
  NonNegative(p.altitude_integral_gain, "altitude_integral_gain");
  Positive(p.max_climb_rate_m_s, "max_climb_rate_m_s");
  NonNegative(p.max_integral_accel_m_s2, "max_integral_accel_m_s2");
  Positive(p.integral_band_m, "integral_band_m");
  Positive(p.max_tilt_rad, "max_tilt_rad");
  Check(p.max_tilt_rad < 0.5 * M_PI, "max_tilt_rad", "below pi/2", p.max_tilt_rad);
  Positive(p.attitude_frequency_rad_s, "attitude_frequency_rad_s");
  Positive(p.attitude_damping, "attitude_damping");
}

HoverController::HoverController(const vehicle::VehicleModel& model,
                                 const HoverControllerParams& params)
    : model_(model), params_(params) {
  vehicle::ValidateVehicleModel(model_);
  ValidateHoverControllerParams(params_);
  allocation_inverse_ = model_.CalcAllocationInverse();
  DeclareVectorInputPort("state", BodyState::kSize);
  DeclareVectorInputPort("position_ref", 3);
  DeclareVectorOutputPort("rpm_cmd", 3, &HoverController::CalcRpm);
  DeclareContinuousState(0, 0, 1);
}

HoverController::Command HoverController::CalcCommand(const Context& context) const {
  const HoverControllerParams& p = params_;
  const vehicle::VehicleModel& m = model_;
  const Eigen::VectorXd& x = get_input_port(0).Eval(context);
  const Eigen::VectorXd& ref = get_input_port(1).Eval(context);
  const Eigen::Vector3d pos = BodyState::Position(x);
  const Eigen::Matrix3d R = BodyState::Attitude(x).normalized().toRotationMatrix();
  const Eigen::Vector3d v = BodyState::Velocity(x);
  const Eigen::Vector3d w = BodyState::AngularVelocity(x);
  const Eigen::Vector3d e = ref.head<3>() - pos;

  // Outer loops: desired acceleration (W).
  Eigen::Vector3d a;
  const Eigen::Vector2d v_xy = SaturateNorm(p.position_gain_1_s * e.head<2>(), p.max_speed_m_s);
  a.head<2>() = p.velocity_gain_1_s * (v_xy - v.head<2>());
  const double v_z = std::clamp(p.altitude_gain_1_s * e.z(), -p.max_climb_rate_m_s,
                                p.max_climb_rate_m_s);
  const double integral = context.get_continuous_state()[0];
  a.z() = p.climb_rate_gain_1_s * (v_z - v.z()) + p.altitude_integral_gain * integral;

  // Desired thrust vector, tilt-limited.
  Eigen::Vector3d F = m.mass_kg * (a + Eigen::Vector3d(0.0, 0.0, m.gravity_m_s2));
  F.z() = std::max(F.z(), 0.1 * m.mass_kg * m.gravity_m_s2);
  F.head<2>() = SaturateNorm(F.head<2>(), std::tan(p.max_tilt_rad) * F.z());
  const Eigen::Vector3d z_b = R.col(2);

  Command c;
  c.thrust_n = std::max(0.0, F.dot(z_b));
  const Eigen::Vector3d e_B = R.transpose() * z_b.cross(F.normalized());
  const Eigen::Matrix3d J = m.inertia_kg_m2.asDiagonal();
  const double wn = p.attitude_frequency_rad_s;
  const Eigen::Vector3d alpha = wn * wn * e_B - 2.0 * p.attitude_damping * wn * w;
  const Eigen::Vector3d tau = J * alpha + w.cross(J * w);
  c.torque_n_m = Eigen::Vector3d(tau.x(), tau.y(), 0.0);

  c.rotor_thrust_n = allocation_inverse_ * Eigen::Vector3d(c.thrust_n, tau.x(), tau.y());
  c.rpm = m.CalcRpmForThrusts(c.rotor_thrust_n);
  return c;
}

void HoverController::CalcRpm(const Context& context, Eigen::VectorXd* y) const {
  *y = CalcCommand(context).rpm;
}

void HoverController::DoCalcTimeDerivatives(const Context& context,
                                            ContinuousState* derivatives) const {
  const double e_z =
      get_input_port(1).Eval(context)[2] - BodyState::Position(get_input_port(0).Eval(context)).z();
  const double integral = context.get_continuous_state()[0];
  const double limit = params_.altitude_integral_gain > 0.0
                           ? params_.max_integral_accel_m_s2 / params_.altitude_integral_gain
                           : 0.0;
  // Anti-windup: only near the set point, and not beyond its limit.
  const bool held = std::abs(e_z) >= params_.integral_band_m ||
                    (integral >= limit && e_z > 0.0) || (integral <= -limit && e_z < 0.0);
  (*derivatives)[0] = held ? 0.0 : e_z;
}

}  // namespace spinner::systems
