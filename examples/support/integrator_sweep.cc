#include "examples/support/integrator_sweep.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "spinner/physics/simbody_native_run.h"
#include "spinner/study/csv_writer.h"

namespace spinner::examples {
namespace {

bool IsFixedStep(const std::string& m) { return m == "rk4" || m == "euler"; }

study::Results Row(const RunMeasurement& r) {
  study::Results row;
  row.Set("tol", r.tol);
  row.Set("error", r.error);
  row.Set("rhs_evals", r.rhs_evals);
  row.Set("steps", r.steps);
  row.Set("wall_s", r.wall_s);
  row.Set("timed_runs", r.repeats);
  if (r.step_s > 0.0) row.Set("step_s", r.step_s);
  if (r.capped) row.Set("capped", true);
  row.Set("error_test_failures", r.error_test_failures);
  row.Set("projections", r.projections);
  row.Set("reinitializations", r.reinitializations);
  row.Set("norm_drift", r.norm_drift);
  return row;
}

study::Results Ratio(const RatioEntry& e) {
  study::Results entry;
  entry.Set("tol", e.tol);
  if (e.reached) entry.Set("ratio", e.ratio);
  if (e.reached) entry.Set("spinner_method", e.spinner_method);
  entry.Set("simbody_method", e.simbody_method);
  entry.Set("simbody_error", e.simbody_error);
  entry.Set("simbody_wall_s", e.simbody_wall_s);
  if (e.reached) {
    entry.Set("spinner_tol", e.spinner_tol);
    entry.Set("spinner_error", e.spinner_error);
    entry.Set("spinner_wall_s", e.spinner_wall_s);
  } else {
    entry.Set("note", "no Spinner SUNDIALS run reached Simbody's error at this tolerance");
  }
  if (e.interpolated) {
    entry.Set("interpolated_ratio", e.interpolated_ratio);
    entry.Set("interpolated_method", e.interpolated_method);
  }
  return entry;
}

}  // namespace

bool IsSundialsMethod(const std::string& m) { return m.rfind("cvode-", 0) == 0 || m.rfind("arkode-", 0) == 0; }

ProblemSweep SweepProblem(const IntegrationProblem& problem, const ReferenceSolution& ref, const SweepOptions& o,
                          const std::function<void(double)>& runs_done) {
  ProblemSweep s;
  double done = 0.0;
  const auto record = [&](const std::string& m, const RunMeasurement& r) {
    if (s.rows[m].empty()) s.measured.push_back(m);
    s.rows[m].push_back(r);
    if (IsSundialsMethod(m)) s.sundials.push_back(r);
    if (!IsSundialsMethod(m) && !IsFixedStep(m)) s.simbody.push_back(r);
  };
  const auto failed = [&](const std::string& m, double tol, const std::exception& e) {
    study::Results f;
    f.Set("method", m);
    f.Set("tol", tol);
    f.Set("message", e.what());
    s.events.Append("failures", f);
  };
  const auto sweep = [&](const std::string& m, const std::function<RunMeasurement(double)>& measure) {
    double last = 0.0, before_last = 0.0;
    for (double tol : o.tolerances) {
      const double growth = before_last > 0.0 ? std::max(1.0, last / before_last) : 1.0;
      if (last * growth > o.max_run_wall_s) {
        study::Results skip;
        skip.Set("method", m);
        skip.Set("tol", tol);
        skip.Set("predicted_wall_s", last * growth);
        s.events.Append("skipped", skip);
      } else {
        try {
          const RunMeasurement r = measure(tol);
          record(m, r);
          before_last = std::exchange(last, r.wall_s);
        } catch (const std::exception& e) {
          failed(m, tol, e);
        }
      }
      runs_done(done += 1.0);
    }
  };
  for (const std::string& m : o.methods) {
    if (IsFixedStep(m)) {
      const double t = problem.duration_s();
      try {
        for (const RunMeasurement& r : MeasureFixedStep(problem, ref, m, m == "rk4" ? 4 : 1, o.tolerances,
                                                        std::llround(o.calibration_steps_per_s * t),
                                                        std::llround(o.max_steps_per_s * t), o.timing)) {
          record(m, r);
        }
      } catch (const std::exception& e) {
        failed(m, 0.0, e);
      }
      runs_done(done += static_cast<double>(o.tolerances.size()));
    } else {
      sweep(m, [&](double tol) { return MeasureSpinner(problem, ref, m, tol, 0.0, o.timing); });
    }
  }
  for (const std::string& m : problem.native_spec() != nullptr ? o.natives : std::vector<std::string>()) {
    const physics::SimbodyIntegratorKind kind = physics::ParseSimbodyIntegrator(m);
    sweep(m, [&](double tol) { return MeasureSimbody(problem, ref, kind, tol, o.timing); });
  }
  return s;
}

void ReportSweep(study::Results* results, const std::filesystem::path& dir, const IntegrationProblem& problem,
                 const ReferenceSolution& ref, const ProblemSweep& s, double floor, int repeats) {
  const std::string key = "problems." + problem.name();
  results->Set(key, s.events);
  // --- Rows, CSV and figures. ----------------------------------------------------------------
  results->Set(key + ".methods", s.measured);
  study::CsvWriter csv(dir / (problem.name() + ".csv"),
                       {"method_id", "tol", "step_s", "error", "rhs_evals", "steps", "wall_s", "error_test_failures",
                        "projections", "norm_drift"});
  study::Results work, wall;
  for (size_t id = 0; id < s.measured.size(); ++id) {
    const std::string& m = s.measured[id];
    for (const RunMeasurement& r : s.rows.at(m)) {
      results->Append(key + "." + m, Row(r));
      csv.AddRow({static_cast<double>(id), r.tol, r.step_s, r.error, static_cast<double>(r.rhs_evals),
                  static_cast<double>(r.steps), r.wall_s, static_cast<double>(r.error_test_failures),
                  static_cast<double>(r.projections), r.norm_drift});
    }
    using Axis = std::pair<study::Results*, const char*>;
    for (const auto& [fig, x] : {Axis{&work, "rhs_evals"}, Axis{&wall, "wall_s"}}) {
      study::Results series;
      series.Set("csv", problem.name() + ".csv");
      series.Set("x", x);
      series.Set("y", "error");
      series.Set("label", m);
      series.Set("where.method_id", static_cast<int>(id));
      fig->Append("series", series);
    }
  }
  csv.Close();
  work.Set("file", problem.name() + "_work_precision.png");
  work.Set("title", "Work-precision: " + problem.name() + " (" + ref.method + " reference)");
  work.Set("xlabel", "right-hand-side evaluations");
  wall.Set("file", problem.name() + "_wall.png");
  wall.Set("title", "Error against wall time: " + problem.name());
  wall.Set("xlabel", "wall time [s] (best of >= " + std::to_string(repeats) + " runs)");
  for (study::Results* fig : {&work, &wall}) {
    fig->Set("ylabel", "final-state error");
    fig->Set("logx", true);
    fig->Set("logy", true);
    results->Append("figures", *fig);
  }
  // --- Convergence, the peers, projection, the reference. --------------------------------------
  for (const std::string& m : s.measured) {
    if (IsFixedStep(m)) continue;
    const ConvergenceCheck check = CheckConvergence(s.rows.at(m), floor);
    results->Set(key + ".convergence." + m + ".monotonic", check.monotonic);
    results->Set(key + ".convergence." + m + ".within_100x_tol", check.within_100x_tol);
    results->Set(key + ".convergence." + m + ".max_error_over_tol", check.max_error_over_tol);
  }
  if (problem.native_spec() != nullptr && !s.simbody.empty()) {
    for (const RatioEntry& e : BestRatioVsSimbody(s.sundials, s.simbody)) {
      results->Append(key + ".best_ratio_vs_simbody", Ratio(e));
    }
  } else if (problem.native_spec() != nullptr) {  // a peer, but none of its integrators ran
    results->Set(key + ".best_ratio_note", "no Simbody integrator ran (simbody_integrators.*, study.method)");
  } else {
    results->Set(key + ".best_ratio_note", problem.native_note());
  }
  if (problem.system().HasStateProjection()) {
    double drift = 0.0, before = 0.0, native_drift = 0.0;
    long long projections = 0;
    for (const auto& [m, list] : s.rows) {
      for (const RunMeasurement& r : list) {
        if (IsSundialsMethod(m) || IsFixedStep(m)) {
          drift = std::max(drift, r.norm_drift);
          before = std::max(before, r.constraint_error_before_projection);
          projections += r.projections;
        } else {
          native_drift = std::max(native_drift, r.norm_drift);
        }
      }
    }
    results->Set(key + ".projection.max_norm_drift", drift);
    results->Set(key + ".projection.max_constraint_error_before_projection", before);
    results->Set(key + ".projection.projections", projections);
    if (!s.simbody.empty()) results->Set(key + ".projection.simbody_final_norm_drift", native_drift);
  }
  results->Set(key + ".reference.method", ref.method);
  results->Set(key + ".reference.steps", ref.steps);
  const auto conserved = problem.conserved_quantities();
  for (size_t i = 0; i < conserved.size(); ++i) {
    results->Set(key + ".reference.conservation." + conserved[i].name, ref.conservation_errors[i]);
  }
  if (!ref.check_method.empty()) {
    results->Set(key + ".reference.check_method", ref.check_method);
    results->Set(key + ".reference.check_error", ref.check_error);
  }
  const Eigen::VectorXd x0 = problem.CreateInitialContext()->get_continuous_state_vector();
  for (const auto& [name, value] : problem.DescribeState(x0)) {
    results->Set(key + ".reference.initial_state." + name, value);
  }
  for (const auto& [name, value] : problem.DescribeState(ref.x_final)) {
    results->Set(key + ".reference.final_state." + name, value);
  }
}

}  // namespace spinner::examples
