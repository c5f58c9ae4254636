#include "spinner/physics/spinner_plant.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

#include <Eigen/LU>

#include "spinner/physics/ground_contact.h"
#include "spinner/physics/simbody_plant_internal.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::physics {

using systems::Context;
using vehicle::BodyState;

namespace internal {

/// Where each rotor's speed command lives in a Simbody State: one discrete
/// variable per rotor, allocated by its Motion at realizeTopology.
struct RotorCommandSlots {
  SimTK::SubsystemIndex matter;
  std::array<SimTK::DiscreteVariableIndex, 3> command;
};

}  // namespace internal

namespace {

constexpr double kRpmToRadS = 2.0 * M_PI / 60.0;
constexpr double kGyroscopicsOffScale = 1e-9;

/// The first-order ESC: udot = (u_cmd - u) / tau on one Pin, u_cmd read from
/// the State's discrete variable (set by DoCalcAppliedLoads before each
/// realization through Acceleration).
class RotorSpeedMotion final : public SimTK::Motion::Custom::Implementation {
 public:
  RotorSpeedMotion(const SimTK::MobilizedBody& rotor,
                   std::shared_ptr<internal::RotorCommandSlots> slots, int index, double tau)
      : rotor_(rotor), slots_(std::move(slots)), index_(index), tau_(tau) {}

  Implementation* clone() const override { return new RotorSpeedMotion(*this); }
  SimTK::Motion::Level getLevel(const SimTK::State&) const override {
    return SimTK::Motion::Acceleration;
  }
  void realizeTopology(SimTK::State& state) const override {
    slots_->command[static_cast<size_t>(index_)] = state.allocateDiscreteVariable(
        slots_->matter, SimTK::Stage::Dynamics, new SimTK::Value<SimTK::Real>(0.0));
  }
  void calcPrescribedAcceleration(const SimTK::State& state, int, SimTK::Real* udot) const override {
    const SimTK::Real command =
        state.getDiscreteVariable(slots_->matter, slots_->command[static_cast<size_t>(index_)])
            .getValue<SimTK::Real>();
    udot[0] = (command - rotor_.getOneU(state, 0)) / tau_;
  }

 private:
  SimTK::MobilizedBody rotor_;
  std::shared_ptr<internal::RotorCommandSlots> slots_;
  int index_;
  double tau_;
};

Eigen::Vector3d Hub(const SpinnerParams& p, int i) {
  const Eigen::Vector2d& xy = p.rotor_xy_m[static_cast<size_t>(i)];
  return Eigen::Vector3d(xy.x(), xy.y(), p.hub_height_m);
}

double AxialInertia(const SpinnerParams& p) {
  return p.rotor_axial_inertia_kg_m2 * (p.rotor_gyroscopics ? 1.0 : kGyroscopicsOffScale);
}

MultibodySpec BuildSpec(const SpinnerParams& p,
                        const std::shared_ptr<internal::RotorCommandSlots>& slots) {
  ValidateSpinnerParams(p);
  const double Ia = AxialInertia(p);
  RigidBodySpec rotor;
  rotor.mass_kg = p.rotor_mass_kg;
  rotor.inertia_kg_m2 = Eigen::Vector3d(0.5 * Ia, 0.5 * Ia, Ia).asDiagonal();

  // The airframe: the vehicle less the rotors, its com placed so that the
  // total com is at Bo, its inertia (about its own com) what is left of J.
  RigidBodySpec airframe;
  airframe.mass_kg = p.mass_kg - 3.0 * p.rotor_mass_kg;
  Eigen::Matrix3d J = p.inertia_kg_m2.asDiagonal();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d r = Hub(p, i);
    J -= rotor.inertia_kg_m2 +
         p.rotor_mass_kg * (r.squaredNorm() * Eigen::Matrix3d::Identity() - r * r.transpose());
    c -= p.rotor_mass_kg * r;
  }
  c /= airframe.mass_kg;
  J -= airframe.mass_kg * (c.squaredNorm() * Eigen::Matrix3d::Identity() - c * c.transpose());
  airframe.com_m = c;
  airframe.inertia_kg_m2 = J;

  MultibodySpec spec;
  spec.AddFreeBody("airframe", airframe, /*ports=*/true);  // outputs for the IMU
  spec.RemoveLoadInputs(0);  // the plant computes its own loads
  for (int i = 0; i < 3; ++i) {
    spec.AddPinBody("rotor" + std::to_string(i), rotor, 0,
                    Eigen::Isometry3d(Eigen::Translation3d(Hub(p, i))));
  }
  spec.set_gravity(Eigen::Vector3d(0.0, 0.0, -p.gravity_m_s2));
  const double tau = p.motor_time_constant_s;
  spec.AddSimbodyHook([slots, tau](internal::SimbodyModel* m) {
    slots->matter = m->matter.getMySubsystemIndex();
    for (int i = 0; i < 3; ++i) {
      SimTK::MobilizedBody& body = m->bodies[static_cast<size_t>(1 + i)];
      SimTK::Motion::Custom(body, new RotorSpeedMotion(body, slots, i, tau));
    }
  });
  return spec;
}

RotorAeroParams AeroParams(const SpinnerParams& p) {
  RotorAeroParams a;
  a.radius_m = p.rotor_radius_m;
  a.solidity = p.solidity;
  a.lift_slope_per_rad = p.lift_slope_per_rad;
  a.profile_drag_coeff = p.profile_drag_coeff;
  a.air_density_kg_m3 = p.air_density_kg_m3;
  a.thrust_coeff_n_s2 = p.thrust_coeff_n_s2();
  return a;
}

// Adds a force at a point to a breakdown entry (torque about Bo) and to the loads.
void Apply(const Eigen::Vector3d& point_B, const Eigen::Vector3d& f_B, Wrench* w,
           AppliedLoads* loads) {
  w->force += f_B;
  w->torque += point_B.cross(f_B);
  if (loads) loads->AddForceAtPoint(SpinnerPlant::airframe_body(), point_B, f_B);
}

}  // namespace

SpinnerPlant::SpinnerPlant(const SpinnerParams& params)
    : SpinnerPlant(params, std::make_shared<internal::RotorCommandSlots>()) {}

SpinnerPlant::SpinnerPlant(const SpinnerParams& params,
                           std::shared_ptr<internal::RotorCommandSlots> slots)
    : SimbodyPlant(BuildSpec(params, slots)), params_(params), slots_(std::move(slots)) {
  aero_ = std::make_unique<RotorAero>(AeroParams(params_));
  plate_ = std::make_unique<AntiTorquePlate>(params_.plate, params_.air_density_kg_m3);
  k_t_rad_ = params_.thrust_coeff_n_s2();
  body_drag_ = params_.drag_kg_s;
  if (params_.rotor_drag) {
    const double c_h = 3.0 * aero_->h_force_coeff() * params_.CalcHoverRpm().mean() * kRpmToRadS;
    body_drag_.x() -= c_h;
    body_drag_.y() -= c_h;
  }

  using systems::OutputDependence;
  rpm_cmd_ = DeclareVectorInputPort("rpm_cmd", 3).get_index();
  wind_ = DeclareVectorInputPort("wind", 3).get_index();
  state_ = DeclareVectorOutputPort("state", BodyState::kSize, &SpinnerPlant::CalcState,
                                   OutputDependence::kStateOnly)
               .get_index();
  position_ = DeclareVectorOutputPort("position", 3, &SpinnerPlant::CalcPosition,
                                      OutputDependence::kStateOnly)
                  .get_index();
  rotor_rpm_ = DeclareVectorOutputPort("rotor_rpm", 3, &SpinnerPlant::CalcRotorRpm,
                                       OutputDependence::kStateOnly)
                   .get_index();
  specific_force_ = DeclareVectorOutputPort("specific_force", 3, &SpinnerPlant::CalcSpecificForce,
                                            OutputDependence::kInputsAndState)
                        .get_index();
  angular_acceleration_ =
      DeclareVectorOutputPort("angular_acceleration", 3, &SpinnerPlant::CalcAngularAcceleration,
                              OutputDependence::kInputsAndState)
          .get_index();
}

SpinnerPlant::~SpinnerPlant() = default;

// --- State ----------------------------------------------------------------------------

void SpinnerPlant::SetSpinnerState(Context* context, const SpinnerState& s) const {
  if (!s.rotor_rpm.allFinite() || s.rotor_rpm.minCoeff() < 0.0) {
    throw std::invalid_argument("SpinnerPlant '" + GetPathName() +
                                "': SetSpinnerState needs finite rotor speeds >= 0 rev/min");
  }
  if (!s.w_B.allFinite()) {
    throw std::invalid_argument("SpinnerPlant '" + GetPathName() +
                                "': SetSpinnerState needs a finite body rate");
  }
  SetPose(context, s.p_W, s.q_WB);
  const Eigen::Quaterniond q = s.q_WB.normalized();
  SetVelocity(context, q * s.w_B, s.v_W);
  for (int i = 0; i < 3; ++i) {
    SetPinRate(context, rotor_body(i), params_.spin[i] * s.rotor_rpm[i] * kRpmToRadS);
  }
}

SpinnerState SpinnerPlant::GetSpinnerState(const Context& context) const {
  ValidateContext(context);
  Eigen::VectorXd y(BodyState::kSize);
  CalcState(context, &y);
  const BodyState body = BodyState::FromVector(y);
  SpinnerState s;
  s.p_W = body.p_W;
  s.q_WB = body.q_WB;
  s.v_W = body.v_W;
  s.w_B = body.w_B;
  s.rotor_rpm = RotorRpm(context);
  return s;
}

void SpinnerPlant::SetRestingOnGround(Context* context, double x, double y, double yaw) const {
  SpinnerState s;
  // Static deflection: each foot carries about a third of the weight.
  const double deflection =
      params_.ground_enabled
          ? params_.mass_kg * params_.gravity_m_s2 / (3.0 * params_.ground.stiffness_n_m)
          : 0.0;
  s.p_W = Eigen::Vector3d(x, y, params_.gear_height_m - deflection);
  s.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()));
  SetSpinnerState(context, s);
}

Eigen::Vector3d SpinnerPlant::RotorRpm(const Context& context) const {
  const auto v = context.get_continuous_state().get_v();
  Eigen::Vector3d rpm;
  for (int i = 0; i < 3; ++i) {
    rpm[i] = std::max(0.0, params_.spin[i] * v[body_v_start(rotor_body(i))]) / kRpmToRadS;
  }
  return rpm;
}

// --- Loads ----------------------------------------------------------------------------

void SpinnerPlant::ComputeLoads(const Context& context, const BodyKinematics& k,
                                SpinnerLoads* out, AppliedLoads* loads) const {
  const Eigen::Matrix3d& R = k.R_WB;
  const Eigen::Vector3d w_B = R.transpose() * k.w_WB_W;
  const Eigen::Vector3d v_B = R.transpose() * k.v_WBo_W;
  const Eigen::Vector3d wind_B = R.transpose() * get_input_port(wind_).Eval(context);
  const Eigen::Vector3d z = Eigen::Vector3d::UnitZ();
  out->rotor_rpm = RotorRpm(context);

  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d hub = Hub(params_, i);
    const double omega = out->rotor_rpm[i] * kRpmToRadS;
    // The hub's velocity relative to the air, and its part in the rotor plane.
    const Eigen::Vector3d v_rel = v_B + w_B.cross(hub) - wind_B;
    const Eigen::Vector3d v_inplane = v_rel - z * v_rel.z();
    double factor = 1.0;
    if (params_.inflow_correction && omega > 1.0) {
      factor = aero_->CalcThrustFactor(v_inplane.norm() / (omega * params_.rotor_radius_m));
    }
    const double thrust = k_t_rad_ * omega * omega * factor;
    out->thrust_factor[i] = factor;
    out->thrust_n[i] = thrust;
    Apply(hub, thrust * z, &out->thrust, loads);

    // Drag torque on the rotor; through the motor it reaches the airframe.
    const double drag_torque = -params_.spin[i] * params_.torque_coeff_m * thrust;
    out->rotor_torque.torque.z() += drag_torque;
    if (loads) loads->torque_B[static_cast<size_t>(rotor_body(i))].z() += drag_torque;

    if (params_.rotor_drag) Apply(hub, aero_->CalcHForce(omega, v_inplane), &out->rotor_drag, loads);

    const double v_i = aero_->CalcInducedVelocity(thrust);
    out->induced_velocity_m_s[i] = v_i;
    if (params_.plates_enabled) {
      const Eigen::Vector3d e_r = Eigen::Vector3d(hub.x(), hub.y(), 0.0).normalized();
      const Eigen::Vector3d n = z.cross(e_r);
      const Eigen::Vector3d centre = hub - params_.plate.depth_m * z;
      const double v_n = (wind_B - v_B - w_B.cross(centre)).dot(n);
      const PlateHalfForces f =
          plate_->CalcForces(v_n, params_.plate.swirl_ratio * v_i, params_.spin[i]);
      const Eigen::Vector3d offset = 0.25 * params_.plate.width_m * e_r;
      Apply(centre + offset, f.outer_n * n, &out->plates, loads);
      Apply(centre - offset, f.inner_n * n, &out->plates, loads);
    }

    if (params_.ground_enabled) {
      const Eigen::Vector3d foot(hub.x(), hub.y(), -params_.gear_height_m);
      const Eigen::Vector3d r_W = R * foot;
      const Eigen::Vector3d f_W = CalcGroundContactForce(params_.ground, k.p_WBo_W + r_W,
                                                         k.v_WBo_W + k.w_WB_W.cross(r_W));
      if (f_W.squaredNorm() > 0.0) Apply(foot, R.transpose() * f_W, &out->ground, loads);
    }
  }
  const Eigen::Vector3d drag = -body_drag_.cwiseProduct(v_B - wind_B);
  Apply(Eigen::Vector3d::Zero(), drag, &out->drag, loads);
}

void SpinnerPlant::DoCalcAppliedLoads(const Context& context,
                                      const MultibodyKinematics& kinematics,
                                      AppliedLoads* loads) const {
  SimbodyPlant::DoCalcAppliedLoads(context, kinematics, loads);
  // The motors' speed commands go into the Simbody State the Motions read.
  // The workspace is per-context scratch, so writing to it is legitimate.
  const Eigen::VectorXd& rpm_cmd = get_input_port(rpm_cmd_).Eval(context);
  auto& state = const_cast<SimTK::State&>(EvalSimbody(context, false).state);
  for (int i = 0; i < 3; ++i) {
    const double rpm = std::clamp(rpm_cmd[i], params_.min_rpm, params_.max_rpm);
    state.updDiscreteVariable(slots_->matter, slots_->command[static_cast<size_t>(i)])
        .updValue<SimTK::Real>() = params_.spin[i] * rpm * kRpmToRadS;
  }
  SpinnerLoads breakdown;
  ComputeLoads(context, kinematics[0], &breakdown, loads);
}

SpinnerLoads SpinnerPlant::CalcLoads(const Context& context) const {
  ValidateContext(context);
  SpinnerLoads out;
  ComputeLoads(context, CalcBodyKinematics(context, airframe_body()), &out, nullptr);
  return out;
}

// --- Outputs ----------------------------------------------------------------------------

void SpinnerPlant::CalcState(const Context& context, Eigen::VectorXd* y) const {
  const auto q = context.get_continuous_state().get_q();
  const auto v = context.get_continuous_state().get_v();
  const int iq = body_q_start(airframe_body()), iv = body_v_start(airframe_body());
  const Eigen::Quaterniond q_WB =
      Eigen::Quaterniond(q[iq], q[iq + 1], q[iq + 2], q[iq + 3]).normalized();
  BodyState::Position(*y) = q.segment<3>(iq + 4);
  BodyState::SetAttitude(*y, q_WB);
  BodyState::Velocity(*y) = v.segment<3>(iv + 3);
  BodyState::AngularVelocity(*y) = q_WB.conjugate() * Eigen::Vector3d(v.segment<3>(iv));
}

void SpinnerPlant::CalcPosition(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_continuous_state().get_q().segment<3>(body_q_start(airframe_body()) + 4);
}

void SpinnerPlant::CalcRotorRpm(const Context& context, Eigen::VectorXd* y) const {
  *y = RotorRpm(context);
}

void SpinnerPlant::CalcSpecificForce(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::Matrix<double, 6, 1> a = CalcBodyAcceleration(context, airframe_body());
  const Eigen::Matrix3d& R = EvalSimbody(context, false).kinematics[0].R_WB;
  const Eigen::Vector3d g(0.0, 0.0, -params_.gravity_m_s2);
  *y = R.transpose() * (a.tail<3>() - g);
}

void SpinnerPlant::CalcAngularAcceleration(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::Matrix<double, 6, 1> a = CalcBodyAcceleration(context, airframe_body());
  const Eigen::Matrix3d& R = EvalSimbody(context, false).kinematics[0].R_WB;
  *y = R.transpose() * a.head<3>();
}

// --- Hover analysis ------------------------------------------------------------------------

Eigen::Matrix<double, 6, 1> SpinnerPlant::HoverAcceleration(Context* context, double yaw_rate,
                                                            const Eigen::Vector3d& rpm) const {
  SpinnerState s;
  s.p_W = Eigen::Vector3d(0.0, 0.0, 100.0);  // far from the ground
  s.w_B = Eigen::Vector3d(0.0, 0.0, yaw_rate);
  s.rotor_rpm = rpm.cwiseMax(0.0);
  SetSpinnerState(context, s);
  get_rpm_cmd_input_port().FixValue(context, s.rotor_rpm);
  return CalcBodyAcceleration(*context, airframe_body());  // level: W and B axes coincide
}

Eigen::Vector3d SpinnerPlant::CalcHoverTrimRpm(double yaw_rate) const {
  auto context = CreateDefaultContext();
  get_wind_input_port().FixValue(context.get(), Eigen::Vector3d::Zero());
  Eigen::Vector3d rpm = params_.CalcHoverRpm();
  auto residual = [&](const Eigen::Vector3d& x) {
    const Eigen::Matrix<double, 6, 1> a = HoverAcceleration(context.get(), yaw_rate, x);
    return Eigen::Vector3d(a[5], a[0], a[1]);  // a_z, alpha_x, alpha_y
  };
  Eigen::Vector3d r = residual(rpm);
  for (int iter = 0; iter < 30; ++iter) {
    if (r.cwiseAbs().maxCoeff() < 1e-11) return rpm;
    Eigen::Matrix3d jac;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d x = rpm;
      const double h = 1e-3 * std::max(1.0, std::abs(rpm[j]));
      x[j] += h;
      jac.col(j) = (residual(x) - r) / h;
    }
    rpm -= jac.lu().solve(r);
    r = residual(rpm);
  }
  if (r.cwiseAbs().maxCoeff() < 1e-8) return rpm;
  throw std::runtime_error("SpinnerPlant '" + GetPathName() +
                           "': CalcHoverTrimRpm did not converge at yaw rate " +
                           std::to_string(yaw_rate) + " rad/s");
}

double SpinnerPlant::CalcSteadyYawRate() const {
  auto context = CreateDefaultContext();
  get_wind_input_port().FixValue(context.get(), Eigen::Vector3d::Zero());
  auto yaw_accel = [&](double r) {
    return HoverAcceleration(context.get(), r, CalcHoverTrimRpm(r))[2];
  };
  double a = 0.0, fa = yaw_accel(0.0);
  if (fa == 0.0) return 0.0;
  const double direction = fa > 0.0 ? 1.0 : -1.0;
  double b = 0.0, fb = fa;
  for (double step = 1.0; std::abs(b) < 300.0; step *= 1.5) {
    b = a + direction * step;
    fb = yaw_accel(b);
    if ((fb > 0.0) != (fa > 0.0)) break;
    a = b;
    fa = fb;
  }
  if ((fb > 0.0) == (fa > 0.0)) {
    throw std::runtime_error("SpinnerPlant '" + GetPathName() +
                             "': no steady yaw rate within 300 rad/s");
  }
  // Illinois (modified regula falsi): robust and superlinear.
  for (int iter = 0; iter < 100 && std::abs(b - a) > 1e-10; ++iter) {
    const double c = b - fb * (b - a) / (fb - fa);
    const double fc = yaw_accel(c);
    if ((fc > 0.0) == (fb > 0.0)) {
      fa *= 0.5;
    } else {
      a = b;
      fa = fb;
    }
    b = c;
    fb = fc;
    if (fc == 0.0) break;
  }
  return b;
}

}  // namespace spinner::physics
