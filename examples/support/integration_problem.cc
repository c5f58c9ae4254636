#include "examples/support/integration_problem.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <sstream>
#include <stdexcept>
#include <utility>


#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"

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

}  // namespace spinner::examples
