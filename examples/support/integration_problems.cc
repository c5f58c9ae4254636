#include "examples/support/integration_problems.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "examples/support/spinner_hover.h"
#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/mass_spring_damper.h"
#include "spinner/physics/simbody_plant.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/sensors/noise.h"

namespace spinner::examples {

using systems::Context;

// --- The oscillator ---------------------------------------------------------------------

namespace {

class OscillatorProblem final : public IntegrationProblem {
 public:
  explicit OscillatorProblem(const OscillatorParams& p)
      : IntegrationProblem("oscillator", p.duration_s), plant_(PlantParams(p)) {
    w_ = plant_.natural_frequency_rad_s();
    const double amplitude = std::hypot(p.x0_m, p.v0_m_s / w_);
    scale_ = amplitude > 0.0 ? amplitude : 1.0;
  }

  const systems::System& system() const override { return plant_; }
  std::unique_ptr<Context> CreateInitialContext() const override {
    auto context = plant_.CreateDefaultContext();
    plant_.get_input_port(0).FixValue(context.get(), Eigen::VectorXd::Zero(1));
    return context;
  }
  StateScales state_scales() const override { return {scale_, w_ * scale_, 1.0}; }
  double CalcError(const Eigen::VectorXd& x, const Eigen::VectorXd& x_ref) const override {
    return std::hypot(x[0] - x_ref[0], (x[1] - x_ref[1]) / w_);
  }
  std::vector<ConservedQuantity> conserved_quantities() const override {
    if (plant_.params().damping_n_s_m != 0.0) return {};
    const double m = plant_.params().mass_kg, k = plant_.params().stiffness_n_m;
    return {{"energy", [m, k](const Context& c) {
               const auto x = c.get_continuous_state_vector();
               return Eigen::VectorXd::Constant(1, 0.5 * m * x[1] * x[1] + 0.5 * k * x[0] * x[0]);
             }}};
  }
  ReferenceSolution CalcReference(const ReferenceOptions&) const override {
    ReferenceSolution ref;
    ref.x_final = plant_.CalcFreeResponse(duration_s());
    ref.method = "closed form";
    auto initial = CreateInitialContext(), final_state = CreateInitialContext();
    final_state->SetContinuousState(ref.x_final);
    for (const ConservedQuantity& c : conserved_quantities()) {
      ref.conservation_errors.push_back(RelativeChange(c.calc(*final_state), c.calc(*initial)));
    }
    return ref;
  }

 private:
  static physics::MassSpringDamperParams PlantParams(const OscillatorParams& p) {
    physics::MassSpringDamperParams m;
    m.mass_kg = p.mass_kg;
    m.stiffness_n_m = p.stiffness_n_m;
    m.damping_n_s_m = p.damping_n_s_m;
    m.x0_m = p.x0_m;
    m.v0_m_s = p.v0_m_s;
    return m;
  }

  physics::MassSpringDamper plant_;
  double w_ = 1.0, scale_ = 1.0;
};

// --- The torque-free rigid body ----------------------------------------------------------

physics::MultibodySpec RigidBodySpec(const RigidBodyParams& p) {
  physics::RigidBodySpec body;
  body.mass_kg = p.mass_kg;
  body.inertia_kg_m2 = p.inertia_kg_m2.asDiagonal();
  physics::MultibodySpec spec;
  spec.AddFreeBody("body", body);
  spec.set_gravity(Eigen::Vector3d::Zero());
  return spec;
}

class RigidBodyProblem final : public IntegrationProblem {
 public:
  explicit RigidBodyProblem(const RigidBodyParams& p)
      : IntegrationProblem("rigid_body", p.duration_s), params_(p), plant_(RigidBodySpec(p)) {
    if (!(p.w0_body_rad_s.norm() > 0.0)) {
      throw std::invalid_argument("rigid body problem: the initial angular velocity must be non-zero");
    }
  }

  const systems::System& system() const override { return plant_; }
  std::unique_ptr<Context> CreateInitialContext() const override {
    auto context = plant_.CreateDefaultContext();
    const Eigen::Vector3d& rv = params_.rotation_vector0_rad;
    const Eigen::Quaterniond q0 =
        rv.norm() > 0.0 ? Eigen::Quaterniond(Eigen::AngleAxisd(rv.norm(), rv.normalized()))
                        : Eigen::Quaterniond::Identity();
    plant_.SetPose(context.get(), params_.p0_m, q0);
    plant_.SetVelocity(context.get(), q0 * params_.w0_body_rad_s, params_.v0_m_s);
    plant_.get_force_input_port().FixValue(context.get(), Eigen::Vector3d::Zero());
    plant_.get_torque_input_port().FixValue(context.get(), Eigen::Vector3d::Zero());
    return context;
  }
  StateScales state_scales() const override { return {1.0, params_.w0_body_rad_s.norm(), 1.0}; }
  double CalcError(const Eigen::VectorXd& x, const Eigen::VectorXd& r) const override {
    const double sign = x.head<4>().dot(r.head<4>()) < 0.0 ? -1.0 : 1.0;
    const double dw = (x.segment<3>(7) - r.segment<3>(7)).norm() / r.segment<3>(7).norm();
    return std::sqrt((x.head<4>() - sign * r.head<4>()).squaredNorm() +
                     (x.segment<3>(4) - r.segment<3>(4)).squaredNorm() + dw * dw +
                     (x.segment<3>(10) - r.segment<3>(10)).squaredNorm());
  }
  std::vector<ConservedQuantity> conserved_quantities() const override {
    const physics::SimbodyPlant* plant = &plant_;
    return {{"kinetic_energy",
             [plant](const Context& c) {
               return Eigen::VectorXd::Constant(1, plant->CalcKineticEnergy(c));
             }},
            {"angular_momentum_world",
             [plant](const Context& c) {
               return Eigen::VectorXd(plant->CalcMomentumWorld(c).head<3>());
             }},
            {"linear_momentum_world", [plant](const Context& c) {
               return Eigen::VectorXd(plant->CalcMomentumWorld(c).tail<3>());
             }}};
  }
  const physics::MultibodySpec* native_spec() const override { return &plant_.spec(); }

 private:
  RigidBodyParams params_;
  physics::SimbodyPlant plant_;
};

// --- SPINNER in a spinning hover ------------------------------------------------------------

class SpinnerHoverProblem final : public IntegrationProblem {
 public:
  explicit SpinnerHoverProblem(const SpinnerHoverParams& p)
      : IntegrationProblem("spinner_hover", p.duration_s) {
    if (!(std::isfinite(p.altitude_m) && p.altitude_m > 0.0)) {
      throw std::invalid_argument("spinner_hover problem: the altitude must be positive");
    }
    if (!(std::isfinite(p.settle_s) && p.settle_s >= 0.0)) {
      throw std::invalid_argument("spinner_hover problem: settle_s must be >= 0");
    }
    const HoverPerturbation& d = p.initial_perturbation;
    for (double sigma : {d.position_m, d.velocity_m_s, d.attitude_rad, d.rate_rad_s}) {
      if (!(std::isfinite(sigma) && sigma >= 0.0)) {
        throw std::invalid_argument("spinner_hover problem: the initial perturbation's sigmas must be >= 0");
      }
    }
    const Eigen::Vector3d position(0.0, 0.0, p.altitude_m);
    systems::DiagramBuilder builder;
    systems_ = AddSpinnerHover(&builder, p.vehicle, p.controller, position);
    diagram_ = builder.Build();
    w0_ = p.steady_spin ? systems_.plant->CalcSteadyYawRate() : p.yaw_rate_rad_s;
    if (!(std::isfinite(w0_) && std::abs(w0_) > 0.0)) {
      throw std::invalid_argument("spinner_hover problem: the yaw rate must be non-zero");
    }
    auto context = diagram_->CreateDefaultContext();
    SetSpinningHover(*diagram_, systems_, context.get(), position, w0_);
    x0_ = context->get_continuous_state_vector();
    if (p.settle_s > 0.0) {
      systems::IntegratorConfig config;
      config.variable.rtol = 1e-12;
      config.variable.atol_per_state = AbsoluteTolerancesFor(*context, 1e-12);
      systems::Simulator sim(*diagram_, std::move(context));
      sim.set_integrator(systems::MakeIntegrator("arkode-verner", config));
      sim.Initialize();
      sim.AdvanceTo(p.settle_s);
      x0_ = sim.get_context().get_continuous_state_vector();
    }
    if (d.any()) Perturb(d, p.seed);
  }

  const systems::System& system() const override { return *diagram_; }
  std::unique_ptr<Context> CreateInitialContext() const override {
    auto context = diagram_->CreateDefaultContext();
    context->SetTime(0.0);
    context->SetContinuousState(x0_);
    return context;
  }
  StateScales state_scales() const override { return {1.0, std::abs(w0_), 1.0}; }
  double CalcError(const Eigen::VectorXd& x, const Eigen::VectorXd& x_ref) const override {
    const physics::SpinnerState a = Airframe(x), r = Airframe(x_ref);
    const double sign = a.q_WB.coeffs().dot(r.q_WB.coeffs()) < 0.0 ? -1.0 : 1.0;
    const double dw = (a.w_B - r.w_B).norm() / std::abs(w0_);
    return std::sqrt((a.q_WB.coeffs() - sign * r.q_WB.coeffs()).squaredNorm() +
                     (a.p_W - r.p_W).squaredNorm() + dw * dw + (a.v_W - r.v_W).squaredNorm());
  }
  std::string native_note() const override {
    return "no Simbody peer for this problem: its loads (thrust, rotor drag, plates, the "
           "controller's commands) come from Spinner blocks, not Simbody force elements";
  }
  std::vector<std::pair<std::string, double>> DescribeState(const Eigen::VectorXd& x) const override {
    auto context = CreateInitialContext();
    context->SetContinuousState(x);
    const physics::SpinnerState s =
        systems_.plant->GetSpinnerState(diagram_->GetSubsystemContext(*systems_.plant, *context));
    const Eigen::Vector3d z_b = s.q_WB.normalized() * Eigen::Vector3d::UnitZ();
    const double integral =
        diagram_->GetSubsystemContext(*systems_.controller, *context).get_continuous_state_vector()[0];
    return {{"yaw_rate_rad_s", s.w_B.z()},
            {"roll_pitch_rate_rad_s", s.w_B.head<2>().norm()},
            {"tilt_rad", std::acos(std::clamp(z_b.z(), -1.0, 1.0))},
            {"altitude_m", s.p_W.z()},
            {"horizontal_offset_m", s.p_W.head<2>().norm()},
            {"speed_m_s", s.v_W.norm()},
            {"rotor_rpm_mean", s.rotor_rpm.mean()},
            {"altitude_integral_m_s", integral}};
  }

 private:
  // x0_ offset as SpinnerHoverParams::initial_perturbation says: the airframe's pose and
  // velocity only (SetPose, SetVelocity), the rotors and the controller as they are.
  void Perturb(const HoverPerturbation& d, std::uint64_t seed) {
    // Counter-based draws (noise.h): the same numbers on every platform and standard library.
    const std::uint64_t key = systems::StreamKey(seed, 0x484f564552ull);  // "HOVER"
    std::uint64_t counter = 0;
    const auto draw = [&](double sigma) {
      Eigen::Vector3d n;
      for (int i = 0; i < 3; ++i) n[i] = systems::GaussianFromBits(systems::RandomBits(key, counter++));
      return Eigen::Vector3d(sigma * n);
    };
    const Eigen::Vector3d dp = draw(d.position_m), dv = draw(d.velocity_m_s);
    const Eigen::Vector3d dtheta = draw(d.attitude_rad), dw = draw(d.rate_rad_s);
    auto context = CreateInitialContext();
    systems::Context& plant = diagram_->GetMutableSubsystemContext(*systems_.plant, context.get());
    const physics::SpinnerState s = systems_.plant->GetSpinnerState(plant);
    Eigen::Quaterniond q = s.q_WB.normalized();
    if (dtheta.norm() > 0.0) q = q * Eigen::Quaterniond(Eigen::AngleAxisd(dtheta.norm(), dtheta.normalized()));
    q.normalize();
    systems_.plant->SetPose(&plant, s.p_W + dp, q);
    systems_.plant->SetVelocity(&plant, q * (s.w_B + dw), s.v_W + dv);
    x0_ = context->get_continuous_state_vector();
  }

  physics::SpinnerState Airframe(const Eigen::VectorXd& x) const {
    auto context = CreateInitialContext();
    context->SetContinuousState(x);
    physics::SpinnerState s =
        systems_.plant->GetSpinnerState(diagram_->GetSubsystemContext(*systems_.plant, *context));
    s.q_WB.normalize();
    return s;
  }

  std::unique_ptr<systems::Diagram> diagram_;
  SpinnerHoverSystems systems_;
  double w0_ = 0.0;
  Eigen::VectorXd x0_;
};

}  // namespace

std::unique_ptr<IntegrationProblem> MakeOscillatorProblem(const OscillatorParams& params) {
  return std::make_unique<OscillatorProblem>(params);
}

std::unique_ptr<IntegrationProblem> MakeRigidBodyProblem(const RigidBodyParams& params) {
  return std::make_unique<RigidBodyProblem>(params);
}

std::unique_ptr<IntegrationProblem> MakeSpinnerHoverProblem(const SpinnerHoverParams& params) {
  return std::make_unique<SpinnerHoverProblem>(params);
}

}  // namespace spinner::examples
