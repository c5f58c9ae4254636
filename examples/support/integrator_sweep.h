#pragma once
/// @file
/// The integrator accuracy study's sweep of one problem (spinner-integrators), and its report.
///
/// SweepProblem runs every method at every tolerance, loosest first (integration_problem.h):
/// adaptive methods (MeasureSpinner), then the fixed-step ones (MeasureFixedStep, at steps
/// aimed at the same errors: rk4 order 4, euler order 1, calibrated at calibration_steps_per_s
/// and capped at max_steps_per_s of simulated time), then Simbody's own integrators on problems
/// with a Simbody peer. A method's tighter tolerances are skipped once its next run is predicted
/// (its last run's wall time times the growth from the one before) to exceed max_run_wall_s; a
/// run that throws is a failure. Both are recorded, in order, as `skipped` and `failures`
/// entries.
///
/// ReportSweep writes, under problems.<name> of results.json: those entries, `methods`
/// (method_id -> name), each method's rows {tol, error, rhs_evals, steps, wall_s, timed_runs,
/// step_s, capped, error_test_failures, projections, reinitializations, norm_drift}, the
/// adaptive methods' convergence {monotonic, within_100x_tol, max_error_over_tol},
/// best_ratio_vs_simbody (or best_ratio_note), projection (systems with one) and reference
/// {method, steps, conservation, check, initial_state, final_state}; <name>.csv (every row,
/// method_id indexing `methods`) and the figures <name>_work_precision.png and <name>_wall.png.

#include <filesystem>
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "examples/support/integration_problem.h"
#include "spinner/study/results.h"

namespace spinner::examples {

struct SweepOptions {
  std::vector<std::string> methods;  ///< Spinner's (integrator_factory.h names)
  std::vector<std::string> natives;  ///< Simbody's, for problems with a Simbody peer
  std::vector<double> tolerances;    ///< loosest first
  Timing timing;
  double calibration_steps_per_s = 100, max_steps_per_s = 20000, max_run_wall_s = 5.0;
};

struct ProblemSweep {
  std::vector<std::string> measured;  ///< method_id -> name
  std::map<std::string, std::vector<RunMeasurement>> rows;
  std::vector<RunMeasurement> sundials, simbody;
  study::Results events;  ///< `skipped` and `failures`, in the order they happened
};

bool IsSundialsMethod(const std::string& method);

/// `runs_done` is called with the count of runs done (or skipped) so far, for a progress bar.
ProblemSweep SweepProblem(const IntegrationProblem& problem, const ReferenceSolution& reference,
                          const SweepOptions& options, const std::function<void(double)>& runs_done);

void ReportSweep(study::Results* results, const std::filesystem::path& dir, const IntegrationProblem& problem,
                 const ReferenceSolution& reference, const ProblemSweep& sweep, double roundoff_floor, int repeats);

}  // namespace spinner::examples
