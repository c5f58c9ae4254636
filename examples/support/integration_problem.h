#pragma once
/// @file
/// IntegrationProblem: one problem of the integrator accuracy study (spinner-integrators), and
/// how the study measures an integrator on it.
///
/// A problem is a system, an initial context, a duration, a reference final state and an error
/// measure. Optional: typical state scales (absolute tolerances are tol * scale), conserved
/// quantities (checked on the reference run) and a MultibodySpec for Simbody's own integrators.
/// Adding one is a short class (integration_problems.h has the study's three):
/// @code
///   class VehicleProblem final : public IntegrationProblem {
///    public:
///     explicit VehicleProblem(double duration_s) : IntegrationProblem("vehicle", duration_s) {
///       diagram_ = BuildSimulatedVehicle(...);   // plant + constant inputs
///     }
///     const systems::System& system() const override { return *diagram_; }
///     std::unique_ptr<systems::Context> CreateInitialContext() const override {
///       auto context = diagram_->CreateDefaultContext();  ... set the hover state ...
///       return context;
///     }
///     StateScales state_scales() const override { return {1.0, 10.0, 1000.0}; }
///    private:
///     std::unique_ptr<systems::Diagram> diagram_;
///   };
/// @endcode
/// Its reference is then a tight run (CalcReference's default) and its error the norm of the
/// state difference (CalcError's default).
///
/// Measuring (MeasureSpinner): the problem's system runs in Spinner's Simulator from a fresh
/// initial context to duration_s with the named integrator (integrator_factory.h), rtol = tol and
/// per-state atol = tol * state_scales() (AbsoluteTolerances), or a fixed step. The wall time
/// covers the Simulator's construction, Initialize and AdvanceTo -- not building the system or
/// its context -- and is the best of several runs (Timing; the machine is noisy). The first run also
/// records, after every step, the system's constraint error (System::CalcConstraintError: for a
/// SimbodyPlant max |1 - |q|| over its quaternions), which is after the projection the
/// integrator applies; that per-step monitor is absent from the other runs. MeasureSimbody runs
/// native_spec() from the same initial state with RunSimbodyNative at accuracy = tol.

#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "spinner/physics/multibody_spec.h"
#include "spinner/physics/simbody_native_run.h"
#include "spinner/systems/framework/context.h"
#include "spinner/systems/framework/system.h"

namespace spinner::examples {

/// Typical magnitudes of a system's q, v and z states (their units).
struct StateScales {
  double q = 1.0, v = 1.0, z = 1.0;
};

/// A quantity the exact solution conserves, evaluated at a context (scalar or vector).
struct ConservedQuantity {
  std::string name;
  std::function<Eigen::VectorXd(const systems::Context&)> calc;
};

/// How CalcReference's default computes a reference: a tight run, checked by a second one.
struct ReferenceOptions {
  std::string integrator = "arkode-fehlberg78";
  std::string check_integrator = "arkode-verner";  ///< "" = no cross-check
  double rtol = 1e-13;                             ///< atol = rtol * state_scales()
};

struct ReferenceSolution {
  Eigen::VectorXd x_final;
  std::string method;                  ///< "closed form" or "<integrator> rtol <rtol>"
  long long steps = 0;                 ///< of the reference run (0 for a closed form)
  /// Per conserved_quantities() entry: max over every step of the reference run of
  /// |c(t) - c(0)| / |c(0)| (for a closed form: at the final state).
  std::vector<double> conservation_errors;
  std::string check_method;            ///< "" if not cross-checked
  double check_error = 0.0;            ///< CalcError(check run's final state, x_final)
};

class IntegrationProblem {
 public:
  IntegrationProblem(std::string name, double duration_s);  ///< throws unless duration > 0
  virtual ~IntegrationProblem();
  IntegrationProblem(const IntegrationProblem&) = delete;
  IntegrationProblem& operator=(const IntegrationProblem&) = delete;

  const std::string& name() const { return name_; }
  double duration_s() const { return duration_s_; }

  virtual const systems::System& system() const = 0;
  /// A fresh context at t = 0 in the initial state, every input given a value.
  virtual std::unique_ptr<systems::Context> CreateInitialContext() const = 0;
  virtual StateScales state_scales() const { return {}; }
  /// The error of final state `x` against the reference `x_ref`. Default: |x - x_ref|_2.
  virtual double CalcError(const Eigen::VectorXd& x, const Eigen::VectorXd& x_ref) const;
  virtual std::vector<ConservedQuantity> conserved_quantities() const { return {}; }
  /// Default: a run with options.integrator at options.rtol, cross-checked by
  /// options.check_integrator, conservation sampled after every step.
  virtual ReferenceSolution CalcReference(const ReferenceOptions& options) const;
  /// The same system as a plain Simbody model, with initial state = the initial context's
  /// continuous state; nullptr if there is no Simbody peer.
  virtual const physics::MultibodySpec* native_spec() const { return nullptr; }
  /// Why there is no native_spec() (the study's best_ratio_note).
  virtual std::string native_note() const { return "no Simbody peer for this problem"; }
  /// Named physical quantities of state `x` (e.g. a yaw rate), for the results' description of
  /// the initial state and the reference's final one. Default: none.
  virtual std::vector<std::pair<std::string, double>> DescribeState(const Eigen::VectorXd& x) const;

  /// Per-state absolute tolerances tol * state_scales() for `context`.
  Eigen::VectorXd AbsoluteTolerancesFor(const systems::Context& context, double tol) const;
  /// |c - c0| / |c0| (|c - c0| if c0 = 0).
  static double RelativeChange(const Eigen::VectorXd& c, const Eigen::VectorXd& c0);

 private:
  std::string name_;
  double duration_s_;
};

/// How often a measurement repeats its run: at least `repeats` times, and until the runs
/// together took `min_total_s` of wall time (at most `max_repeats` runs). wall_s is the best.
struct Timing {
  int repeats = 3;
  double min_total_s = 0.0;
  int max_repeats = 200;
};

/// One measured run of one method at one tolerance (or step).
struct RunMeasurement {
  std::string method;
  double tol = 0.0;       ///< rtol/accuracy; for fixed-step methods the error the step aims at
  double step_s = 0.0;    ///< fixed-step methods only
  double error = 0.0;     ///< CalcError(final state, reference)
  long long rhs_evals = 0;  ///< Simbody: realizations
  long long steps = 0;
  long long error_test_failures = 0;
  long long projections = 0;
  long long reinitializations = 0;  ///< integrator restarts at events
  double wall_s = 0.0;    ///< best of the repeats
  int repeats = 0;        ///< runs timed
  double norm_drift = 0.0;  ///< max constraint error after each step (Simbody: at the end)
  double constraint_error_before_projection = 0.0;  ///< Integrator::max_constraint_error
  bool capped = false;    ///< fixed step: the step the target needs exceeds the step cap
};

/// An adaptive method ("cvode-bdf", ...) at rtol = tol, or a fixed-step one ("rk4", "euler")
/// with step `step_s`. Throws what the integrator throws (e.g. a SUNDIALS failure).
RunMeasurement MeasureSpinner(const IntegrationProblem& problem, const ReferenceSolution& reference,
                              const std::string& method, double tol, double step_s,
                              const Timing& timing);

RunMeasurement MeasureSimbody(const IntegrationProblem& problem, const ReferenceSolution& reference,
                              physics::SimbodyIntegratorKind kind, double tol,
                              const Timing& timing);

/// Fixed-step methods of order `order`: for each target error in `tolerances` (descending),
/// the step whose error the power law e ~ h^order predicts from the previous run (the first
/// from a run of `calibration_steps` steps), so the errors span the tolerances' range. A
/// target needing more than `max_steps` steps is run once at max_steps (capped = true);
/// later targets are skipped.
std::vector<RunMeasurement> MeasureFixedStep(const IntegrationProblem& problem,
                                             const ReferenceSolution& reference,
                                             const std::string& method, int order,
                                             const std::vector<double>& tolerances,
                                             long long calibration_steps, long long max_steps,
                                             const Timing& timing);

/// For an adaptive method's rows (any order of tol): does the error fall strictly as tol
/// tightens, until it is below `roundoff_floor`, and stay within 100x tol (or the floor)?
struct ConvergenceCheck {
  bool monotonic = true;
  bool within_100x_tol = true;
  double max_error_over_tol = 0.0;
};
ConvergenceCheck CheckConvergence(const std::vector<RunMeasurement>& rows, double roundoff_floor);

/// One entry of best_ratio_vs_simbody: at `tol`, Simbody's fastest native run, and Spinner's
/// fastest SUNDIALS run (at any tolerance) whose error is <= that native run's error.
/// Because the tolerances are a coarse grid, the entry also gives the ratio at exactly the
/// native run's error: each SUNDIALS method's wall time interpolated log-log between its two
/// runs at consecutive tolerances whose errors bracket it, the fastest method's, or `ratio`
/// where that is lower (a run more accurate at less cost).
struct RatioEntry {
  double tol = 0.0;
  std::string simbody_method;
  double simbody_wall_s = 0.0, simbody_error = 0.0;
  bool reached = false;  ///< false: no Spinner run is that accurate
  std::string spinner_method;
  double spinner_tol = 0.0, spinner_wall_s = 0.0, spinner_error = 0.0;
  double ratio = 0.0;    ///< spinner_wall_s / simbody_wall_s
  bool interpolated = false;  ///< false: no method's runs bracket the native error
  std::string interpolated_method;
  double interpolated_ratio = 0.0;
};
std::vector<RatioEntry> BestRatioVsSimbody(const std::vector<RunMeasurement>& spinner_sundials,
                                           const std::vector<RunMeasurement>& simbody);

}  // namespace spinner::examples
