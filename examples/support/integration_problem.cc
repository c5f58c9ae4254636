#include "examples/support/integration_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>

#include <Eigen/Geometry>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "examples/support/spinner_hover.h"
#include "spinner/physics/mass_spring_damper.h"
#include "spinner/physics/simbody_plant.h"
#include "spinner/physics/spinner_plant.h"

namespace spinner::examples {

using systems::Context;
using systems::Integrator;

namespace {

using Clock = std::chrono::steady_clock;

bool IsFixedStep(const std::string& method) { return method == "rk4" || method == "euler"; }

std::string Describe(const std::string& integrator, double rtol) {
  std::ostringstream out;
  out << integrator << " rtol " << rtol;
  return out.str();
}

// One run from a fresh initial context. With `diagnostics`, a monitor records after every
// step the constraint error and each conserved quantity's relative change.
struct SingleRun {
  Eigen::VectorXd x_final;
  systems::IntegratorStatistics stats;
  double wall_s = 0.0;
  double norm_drift = 0.0;
  double constraint_error_before_projection = 0.0;
  std::vector<double> conservation_errors;
};

bool KeepTiming(const Timing& timing, int runs_done, double total_s) {
  if (runs_done < std::max(1, timing.repeats)) return true;
  return total_s < timing.min_total_s && runs_done < timing.max_repeats;
}

using IntegratorMaker = std::function<std::unique_ptr<Integrator>(const Context&)>;

SingleRun RunOnce(const IntegrationProblem& problem, const IntegratorMaker& make, bool diagnostics) {
  std::unique_ptr<Context> context = problem.CreateInitialContext();
  std::unique_ptr<Integrator> integrator = make(*context);
  SingleRun run;
  const std::vector<ConservedQuantity> conserved =
      diagnostics ? problem.conserved_quantities() : std::vector<ConservedQuantity>();
  std::vector<Eigen::VectorXd> c0;
  for (const ConservedQuantity& c : conserved) c0.push_back(c.calc(*context));
  run.conservation_errors.assign(conserved.size(), 0.0);
  const systems::System& system = problem.system();

  const Clock::time_point start = Clock::now();
  systems::Simulator sim(system, std::move(context));
  sim.set_integrator(std::move(integrator));
  if (diagnostics) {
    sim.set_monitor([&](const Context& c) {
      run.norm_drift = std::max(run.norm_drift, system.CalcConstraintError(c));
      for (size_t i = 0; i < conserved.size(); ++i) {
        run.conservation_errors[i] = std::max(
            run.conservation_errors[i], IntegrationProblem::RelativeChange(conserved[i].calc(c), c0[i]));
      }
    });
  }
  sim.Initialize();
  sim.AdvanceTo(problem.duration_s());
  run.wall_s = std::chrono::duration<double>(Clock::now() - start).count();

  run.x_final = sim.get_context().get_continuous_state_vector();
  run.stats = sim.get_integrator().statistics();
  run.constraint_error_before_projection = sim.get_integrator().max_constraint_error();
  return run;
}

IntegratorMaker Maker(const IntegrationProblem& problem, const std::string& method, double tol,
                      double step_s) {
  return [&problem, method, tol, step_s](const Context& context) {
    systems::IntegratorConfig config;
    if (IsFixedStep(method)) {
      config.step = step_s;
    } else {
      config.variable.rtol = tol;
      config.variable.atol_per_state = problem.AbsoluteTolerancesFor(context, tol);
    }
    return systems::MakeIntegrator(method, config);
  };
}

}  // namespace

// --- IntegrationProblem ------------------------------------------------------------------

IntegrationProblem::IntegrationProblem(std::string name, double duration_s)
    : name_(std::move(name)), duration_s_(duration_s) {
  if (!(std::isfinite(duration_s) && duration_s > 0.0)) {
    throw std::invalid_argument("IntegrationProblem '" + name_ +
                                "': the duration must be positive and finite, got " +
                                std::to_string(duration_s));
  }
}

IntegrationProblem::~IntegrationProblem() = default;

double IntegrationProblem::CalcError(const Eigen::VectorXd& x, const Eigen::VectorXd& x_ref) const {
  return (x - x_ref).norm();
}

std::vector<std::pair<std::string, double>> IntegrationProblem::DescribeState(
    const Eigen::VectorXd&) const {
  return {};
}

Eigen::VectorXd IntegrationProblem::AbsoluteTolerancesFor(const Context& context, double tol) const {
  const StateScales s = state_scales();
  return systems::AbsoluteTolerances(context, tol * s.q, tol * s.v, tol * s.z);
}

double IntegrationProblem::RelativeChange(const Eigen::VectorXd& c, const Eigen::VectorXd& c0) {
  const double scale = c0.norm();
  return scale > 0.0 ? (c - c0).norm() / scale : (c - c0).norm();
}

ReferenceSolution IntegrationProblem::CalcReference(const ReferenceOptions& options) const {
  ReferenceSolution ref;
  const SingleRun run = RunOnce(*this, Maker(*this, options.integrator, options.rtol, 0.0), true);
  ref.x_final = run.x_final;
  ref.method = Describe(options.integrator, options.rtol);
  ref.steps = run.stats.steps;
  ref.conservation_errors = run.conservation_errors;
  if (!options.check_integrator.empty()) {
    const SingleRun check =
        RunOnce(*this, Maker(*this, options.check_integrator, options.rtol, 0.0), false);
    ref.check_method = Describe(options.check_integrator, options.rtol);
    ref.check_error = CalcError(check.x_final, ref.x_final);
  }
  return ref;
}

// --- Measuring --------------------------------------------------------------------------

RunMeasurement MeasureSpinner(const IntegrationProblem& problem, const ReferenceSolution& reference,
                              const std::string& method, double tol, double step_s,
                              const Timing& timing) {
  const IntegratorMaker make = Maker(problem, method, tol, step_s);
  RunMeasurement m;
  m.method = method;
  m.tol = tol;
  m.step_s = IsFixedStep(method) ? step_s : 0.0;
  m.wall_s = std::numeric_limits<double>::infinity();
  double total_s = 0.0;
  for (int r = 0; KeepTiming(timing, r, total_s); ++r) {
    const SingleRun run = RunOnce(problem, make, r == 0);
    m.wall_s = std::min(m.wall_s, run.wall_s);
    total_s += run.wall_s;
    m.repeats = r + 1;
    if (r > 0) continue;
    m.error = problem.CalcError(run.x_final, reference.x_final);
    m.rhs_evals = run.stats.rhs_evals;
    m.steps = run.stats.steps;
    m.error_test_failures = run.stats.error_test_failures;
    m.projections = run.stats.projections;
    m.reinitializations = run.stats.reinitializations;
    m.norm_drift = run.norm_drift;
    m.constraint_error_before_projection = run.constraint_error_before_projection;
  }
  return m;
}

RunMeasurement MeasureSimbody(const IntegrationProblem& problem, const ReferenceSolution& reference,
                              physics::SimbodyIntegratorKind kind, double tol,
                              const Timing& timing) {
  const physics::MultibodySpec* spec = problem.native_spec();
  if (spec == nullptr) {
    throw std::logic_error("MeasureSimbody: problem '" + problem.name() + "' has no Simbody peer");
  }
  std::unique_ptr<Context> context = problem.CreateInitialContext();
  physics::NativeRunOptions options;
  options.integrator = kind;
  options.accuracy = tol;
  options.duration_s = problem.duration_s();
  options.x0 = context->get_continuous_state_vector();
  RunMeasurement m;
  m.method = std::string(physics::SimbodyIntegratorName(kind));
  m.tol = tol;
  m.wall_s = std::numeric_limits<double>::infinity();
  double total_s = 0.0;
  for (int r = 0; KeepTiming(timing, r, total_s); ++r) {
    const physics::NativeRunResult run = physics::RunSimbodyNative(*spec, options);
    m.wall_s = std::min(m.wall_s, run.wall_s);
    total_s += run.wall_s;
    m.repeats = r + 1;
    if (r > 0) continue;
    Eigen::VectorXd x(run.q.size() + run.u.size());
    x << run.q, run.u;
    m.error = problem.CalcError(x, reference.x_final);
    m.rhs_evals = run.realizations;
    m.steps = run.steps;
    m.error_test_failures = run.error_test_failures;
    m.projections = run.projections;
    context->SetContinuousState(x);
    m.norm_drift = problem.system().CalcConstraintError(*context);
  }
  return m;
}

std::vector<RunMeasurement> MeasureFixedStep(const IntegrationProblem& problem,
                                             const ReferenceSolution& reference,
                                             const std::string& method, int order,
                                             const std::vector<double>& tolerances,
                                             long long calibration_steps, long long max_steps,
                                             const Timing& timing) {
  const double t = problem.duration_s();
  long long n_prev = std::clamp(calibration_steps, 1LL, max_steps);
  double e_prev = MeasureSpinner(problem, reference, method, 0.0, t / n_prev, Timing{1, 0.0, 1}).error;
  std::vector<double> targets = tolerances;
  std::sort(targets.rbegin(), targets.rend());
  std::vector<RunMeasurement> rows;
  for (double tol : targets) {
    // e ~ C h^order: the step count that brings the last error e_prev to tol.
    const double n_want = e_prev > 0.0 ? n_prev * std::pow(e_prev / tol, 1.0 / order) : n_prev;
    const bool capped = !(n_want <= static_cast<double>(max_steps));
    const long long n = capped ? max_steps : std::max(1LL, std::llround(std::ceil(n_want)));
    RunMeasurement row = MeasureSpinner(problem, reference, method, tol, t / n, timing);
    row.capped = capped;
    rows.push_back(row);
    if (capped) break;
    n_prev = n;
    e_prev = row.error;
  }
  return rows;
}

// --- Analysis ---------------------------------------------------------------------------

ConvergenceCheck CheckConvergence(const std::vector<RunMeasurement>& rows, double roundoff_floor) {
  std::vector<RunMeasurement> sorted = rows;
  std::sort(sorted.begin(), sorted.end(),
            [](const RunMeasurement& a, const RunMeasurement& b) { return a.tol > b.tol; });
  ConvergenceCheck check;
  for (size_t k = 0; k < sorted.size(); ++k) {
    const RunMeasurement& r = sorted[k];
    check.max_error_over_tol = std::max(check.max_error_over_tol, r.error / r.tol);
    if (r.error > 100.0 * r.tol && r.error > roundoff_floor) check.within_100x_tol = false;
    // Once the looser run is at round-off, the tighter one need not improve on it.
    if (k > 0 && r.error >= sorted[k - 1].error && sorted[k - 1].error > roundoff_floor) {
      check.monotonic = false;
    }
  }
  return check;
}

std::vector<RatioEntry> BestRatioVsSimbody(const std::vector<RunMeasurement>& spinner_sundials,
                                           const std::vector<RunMeasurement>& simbody) {
  std::map<double, const RunMeasurement*, std::greater<double>> fastest_native;
  for (const RunMeasurement& r : simbody) {
    const RunMeasurement*& best = fastest_native[r.tol];
    if (best == nullptr || r.wall_s < best->wall_s) best = &r;
  }
  // Each SUNDIALS method's runs, loosest tolerance first.
  std::map<std::string, std::vector<const RunMeasurement*>> curves;
  for (const RunMeasurement& r : spinner_sundials) curves[r.method].push_back(&r);
  for (auto& [method, curve] : curves) {
    std::sort(curve.begin(), curve.end(),
              [](const RunMeasurement* a, const RunMeasurement* b) { return a->tol > b->tol; });
  }
  std::vector<RatioEntry> entries;
  for (const auto& [tol, native] : fastest_native) {
    RatioEntry e;
    e.tol = tol;
    e.simbody_method = native->method;
    e.simbody_wall_s = native->wall_s;
    e.simbody_error = native->error;
    const RunMeasurement* best = nullptr;
    for (const RunMeasurement& r : spinner_sundials) {
      if (r.error <= native->error && (best == nullptr || r.wall_s < best->wall_s)) best = &r;
    }
    for (const auto& [method, curve] : curves) {
      for (size_t k = 1; k < curve.size(); ++k) {
        const RunMeasurement &a = *curve[k - 1], &b = *curve[k];
        const double lo = std::min(a.error, b.error), hi = std::max(a.error, b.error);
        if (!(lo > 0.0 && lo <= native->error && native->error <= hi)) continue;
        const double s = hi > lo ? std::log(native->error / a.error) / std::log(b.error / a.error) : 0.0;
        const double wall = a.wall_s * std::pow(b.wall_s / a.wall_s, s);
        if (!e.interpolated || wall / native->wall_s < e.interpolated_ratio) {
          e.interpolated = true;
          e.interpolated_method = method;
          e.interpolated_ratio = wall / native->wall_s;
        }
      }
    }
    if (best != nullptr) {
      e.reached = true;
      e.spinner_method = best->method;
      e.spinner_tol = best->tol;
      e.spinner_wall_s = best->wall_s;
      e.spinner_error = best->error;
      e.ratio = best->wall_s / native->wall_s;
    }
    // A run that is more accurate at less cost bounds the interpolated ratio too.
    if (e.reached && (!e.interpolated || e.ratio < e.interpolated_ratio)) {
      e.interpolated = true;
      e.interpolated_method = e.spinner_method;
      e.interpolated_ratio = e.ratio;
    }
    entries.push_back(e);
  }
  return entries;
}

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
