// spinner-integrators: which integrator, which tolerance, and what error and cost that buys.
//
// For each problem (examples/support/integration_problem.h), each integrator and each
// tolerance: the final-state error against the problem's reference, the right-hand-side
// evaluations, the steps and the wall time (best of >= study.repeats runs that together take
// >= study.min_timing_s). Adaptive methods run at rtol = tol with per-state atol = tol * the
// problem's state scales; fixed-step methods (rk4, euler) at steps chosen so that their errors
// aim at the same tolerances (their rows' `tol` is that target, `step_s` the step; a target
// needing more than fixed_step.max_steps_per_s is run once at that cap, `capped`). The rigid
// body also runs under Simbody's own integrators at accuracy = tol, on the same body and
// initial state. spinner_hover is the SPINNER vehicle (its `spinner:` configuration, as in
// spinner-plates) in a steady spinning hover under the hover controller; it has no Simbody
// peer (problems.spinner_hover.best_ratio_note) and no events (reinitializations 0). A method's tighter tolerances are skipped (problems.NAME.skipped) once a run
// is predicted to exceed study.max_run_wall_s; solver failures go to problems.NAME.failures.
//
// results.json, per problem NAME:
//   problems.NAME.METHOD                [{tol, error, rhs_evals, steps, wall_s, ...}]
//   problems.NAME.best_ratio_vs_simbody [{tol, ratio, spinner_method, simbody_method,
//                                         interpolated_ratio, ...}]
//   problems.NAME.convergence.METHOD    {monotonic, within_100x_tol, max_error_over_tol}
//   problems.NAME.projection            {max_norm_drift, ...}   (systems with a projection)
//   problems.NAME.reference             {method, conservation: {...}, check_error,
//                                        initial_state: {...}, final_state: {...}, ...}
//                                        (*_state: the problem's DescribeState, if any)
// NAME.csv holds every row (method_id indexes problems.NAME.methods); NAME_work_precision.png
// and NAME_wall.png are drawn by tools/plot_study.py.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/study/config_values.h"
#include "spinner/study/csv_writer.h"
#include "examples/support/integration_problem.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/results.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/simbody_native_run.h"
#include "spinner/physics/spinner_params.h"

namespace spinner {
namespace {

using study::Config;
using study::Positive;
using examples::IntegrationProblem;
using examples::RunMeasurement;

constexpr const char* kStudyYaml = R"(study:
  short: false            # the CI variant: short.* replaces tolerances, repeats and durations
  repeats: 3              # wall time = best of at least this many runs...
  min_timing_s: 0.1       # ...repeated until they took this long together (short runs are noisy)
  tolerances: [1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7, 1.0e-8, 1.0e-9, 1.0e-10]
  roundoff_floor: 1.0e-11 # convergence checks: errors below this are round-off
  max_run_wall_s: 5.0     # skip a method's tighter tolerances once a run would take longer
short:
  tolerances: [1.0e-4, 1.0e-6, 1.0e-8]
  repeats: 1
  duration_s: 1.0         # oscillator, rigid body
  spinner_hover_duration_s: 0.5
integrators:              # Spinner's (diagrams/simulator/integrator_factory.h)
  rk4: true
  euler: true
  cvode-bdf: true
  cvode-adams: true
  arkode-erk: true
  arkode-dp: true
  arkode-bs: true
  arkode-fehlberg45: true
  arkode-verner: true
  arkode-fehlberg78: true
  arkode-dirk: true
simbody_integrators:      # Simbody's own, on problems with a Simbody peer
  simbody-rk-merson: true
  simbody-rk-feldberg: true
  simbody-cpodes-bdf: true
fixed_step:               # rk4, euler: step counts per simulated second
  calibration_steps_per_s: 100
  max_steps_per_s: 20000
reference:                # problems without a closed form: a tight run, cross-checked
  integrator: arkode-fehlberg78
  check_integrator: arkode-verner
  rtol: 1.0e-13
problems:
  oscillator:
    enabled: true
    duration_s: 10.0
    mass_kg: 1.0
    stiffness_n_m: 39.47841760435743   # (2 pi)^2: 1 Hz
    damping_n_s_m: 0.0
    x0_m: 1.0
    v0_m_s: 0.0
  rigid_body:
    enabled: true
    duration_s: 10.0
    mass_kg: 1.15
    inertia_kg_m2: [5.59e-3, 5.77e-3, 6.05e-3]
    w0_body_rad_s: [0.3, -0.2, 9.3]
    rotation_vector0_rad: [0.0534522483824849, 0.1069044967649698, 0.1603567451474547]
    p0_m: [0.5, -0.25, 1.0]
    v0_m_s: [0.2, 0.1, 0.4]
  spinner_hover:          # the vehicle of spinner.* (configs/spinner.yaml) under the hover controller
    enabled: true
    duration_s: 5.0
    altitude_m: 1.0
    steady_spin: true     # start at the plant's steady spin rate (9.24 rad/s with the 30 mm plates)...
    yaw_rate_rad_s: 9.3   # ...or, if false, at this
    settle_s: 0.0         # > 0: first fly this long (rtol 1e-12) from the trim, then t = 0
)";

const study::StudySpec& Spec() {
  static const study::StudySpec spec{
      "integrators",
      "Integrator accuracy study: error, right-hand-side evaluations, steps and wall time of "
      "every integrator at every tolerance, on a harmonic oscillator (closed form), a "
      "torque-free asymmetric rigid body (a Simbody body in Spinner's Simulator, against "
      "Simbody's own integrators) and the SPINNER vehicle spinning in hover under its hover "
      "controller.",
      std::string(physics::DefaultSpinnerYaml()) + kStudyYaml};
  return spec;
}

bool IsSundials(const std::string& m) { return m.rfind("cvode-", 0) == 0 || m.rfind("arkode-", 0) == 0; }
bool IsFixedStep(const std::string& m) { return m == "rk4" || m == "euler"; }

Eigen::Vector3d Vec3(const study::Config& c, const std::string& key) {
  const std::vector<double> v = c.GetDoubles(key);
  if (v.size() != 3) c.ThrowInvalid(key, "needs 3 values");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

// The enabled keys of a map of booleans, each checked against `known`.
std::vector<std::string> Enabled(const study::Config& c, const std::string& map,
                                 const std::vector<std::string>& known) {
  std::vector<std::string> names;
  for (const std::string& name : c.Sub(map).Keys()) {
    if (std::find(known.begin(), known.end(), name) == known.end()) {
      c.ThrowInvalid(map + "." + name, "is not a known integrator");
    }
    if (c.GetBool(map + "." + name)) names.push_back(name);
  }
  return names;
}

std::vector<std::unique_ptr<IntegrationProblem>> Problems(const study::Config& c, bool short_run) {
  std::vector<std::unique_ptr<IntegrationProblem>> problems;
  auto duration = [&](const std::string& p) {
    return short_run ? study::Positive(c, "short.duration_s") : study::Positive(c, "problems." + p + ".duration_s");
  };
  if (c.GetBool("problems.oscillator.enabled")) {
    const study::Config o = c.Sub("problems.oscillator");
    examples::OscillatorParams p;
    p.mass_kg = study::Positive(o, "mass_kg");
    p.stiffness_n_m = study::Positive(o, "stiffness_n_m");
    p.damping_n_s_m = o.GetDouble("damping_n_s_m");
    if (p.damping_n_s_m < 0.0) o.ThrowInvalid("damping_n_s_m", "must be >= 0");
    p.x0_m = o.GetDouble("x0_m");
    p.v0_m_s = o.GetDouble("v0_m_s");
    p.duration_s = duration("oscillator");
    problems.push_back(examples::MakeOscillatorProblem(p));
  }
  if (c.GetBool("problems.rigid_body.enabled")) {
    const study::Config b = c.Sub("problems.rigid_body");
    examples::RigidBodyParams p;
    p.mass_kg = study::Positive(b, "mass_kg");
    p.inertia_kg_m2 = Vec3(b, "inertia_kg_m2");
    if (!(p.inertia_kg_m2.minCoeff() > 0.0)) b.ThrowInvalid("inertia_kg_m2", "must be positive");
    p.w0_body_rad_s = Vec3(b, "w0_body_rad_s");
    if (!(p.w0_body_rad_s.norm() > 0.0)) b.ThrowInvalid("w0_body_rad_s", "must be non-zero");
    p.rotation_vector0_rad = Vec3(b, "rotation_vector0_rad");
    p.p0_m = Vec3(b, "p0_m");
    p.v0_m_s = Vec3(b, "v0_m_s");
    p.duration_s = duration("rigid_body");
    problems.push_back(examples::MakeRigidBodyProblem(p));
  }
  if (c.GetBool("problems.spinner_hover.enabled")) {
    const study::Config h = c.Sub("problems.spinner_hover");
    examples::SpinnerHoverParams p;
    p.vehicle = physics::LoadSpinnerParams(c.Sub("spinner"));
    p.altitude_m = study::Positive(h, "altitude_m");
    p.steady_spin = h.GetBool("steady_spin");
    p.yaw_rate_rad_s = h.GetDouble("yaw_rate_rad_s");
    if (!p.steady_spin && p.yaw_rate_rad_s == 0.0) h.ThrowInvalid("yaw_rate_rad_s", "must be non-zero");
    p.settle_s = h.GetDouble("settle_s");
    if (p.settle_s < 0.0) h.ThrowInvalid("settle_s", "must be >= 0");
    p.duration_s = short_run ? study::Positive(c, "short.spinner_hover_duration_s")
                             : study::Positive(h, "duration_s");
    problems.push_back(examples::MakeSpinnerHoverProblem(p));
  }
  return problems;
}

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

int Run(const study::StudyOptions& options) {
  const study::Config& config = options.config();
  const auto study_start = std::chrono::steady_clock::now();
  const bool short_run = config.GetBool("study.short");
  const std::string mode = short_run ? "short" : "study";
  std::vector<double> tolerances = config.GetDoubles(mode + ".tolerances");
  std::sort(tolerances.rbegin(), tolerances.rend());
  for (double tol : tolerances) {
    if (!(tol > 0.0 && tol < 1.0)) config.ThrowInvalid(mode + ".tolerances", "must be in (0, 1)");
  }
  examples::Timing timing;
  timing.repeats = config.GetInt(mode + ".repeats");
  if (timing.repeats < 1) config.ThrowInvalid(mode + ".repeats", "must be >= 1");
  timing.min_total_s = short_run ? 0.0 : config.GetDouble("study.min_timing_s");
  if (timing.min_total_s < 0.0) config.ThrowInvalid("study.min_timing_s", "must be >= 0");
  const int repeats = timing.repeats;
  const double floor = study::Positive(config, "study.roundoff_floor");
  const double budget_s = study::Positive(config, "study.max_run_wall_s");
  const std::vector<std::string> methods =
      Enabled(config, "integrators", systems::IntegratorNames());
  const std::vector<std::string> natives = Enabled(
      config, "simbody_integrators", {"simbody-rk-merson", "simbody-rk-feldberg", "simbody-cpodes-bdf"});
  examples::ReferenceOptions ref_options;
  ref_options.integrator = config.GetString("reference.integrator");
  ref_options.check_integrator = config.GetString("reference.check_integrator");
  ref_options.rtol = study::Positive(config, "reference.rtol");
  if (!IsSundials(ref_options.integrator)) {
    config.ThrowInvalid("reference.integrator", "must be a SUNDIALS integrator");
  }
  if (!ref_options.check_integrator.empty() && !IsSundials(ref_options.check_integrator)) {
    config.ThrowInvalid("reference.check_integrator", "must be a SUNDIALS integrator or empty");
  }
  const double cal_per_s = study::Positive(config, "fixed_step.calibration_steps_per_s");
  const double max_per_s = study::Positive(config, "fixed_step.max_steps_per_s");
  const auto problems = Problems(config, short_run);

  study::Results results;
  results.Set("short", short_run);
  results.Set("tolerances", tolerances);
  results.Set("repeats", repeats);
  results.Set("min_timing_s", timing.min_total_s);
  const double total_runs = static_cast<double>(problems.size() * (methods.size() + natives.size()) *
                                                tolerances.size());
  study::ProgressBar bar("integrators (runs)", total_runs, !options.quiet());
  double runs_done = 0.0;

  for (const auto& problem : problems) {
    const std::string key = "problems." + problem->name();
    const examples::ReferenceSolution ref = problem->CalcReference(ref_options);
    const bool has_native = problem->native_spec() != nullptr;
    std::vector<std::string> measured;  // method_id -> name
    std::map<std::string, std::vector<RunMeasurement>> rows;
    std::vector<RunMeasurement> sundials, simbody;
    auto record = [&](const std::string& m, const RunMeasurement& r) {
      if (rows[m].empty()) measured.push_back(m);
      rows[m].push_back(r);
      if (IsSundials(m)) sundials.push_back(r);
      if (!IsSundials(m) && !IsFixedStep(m)) simbody.push_back(r);
    };
    auto failed = [&](const std::string& m, double tol, const std::exception& e) {
      study::Results f;
      f.Set("method", m);
      f.Set("tol", tol);
      f.Set("message", e.what());
      results.Append(key + ".failures", f);
    };

    // Tolerances loosest first; a method's tighter ones are skipped once its next run is
    // predicted (from its last two) to exceed the wall-time budget.
    auto sweep = [&](const std::string& m, const std::function<RunMeasurement(double)>& measure) {
      double last = 0.0, before_last = 0.0;
      for (double tol : tolerances) {
        const double growth = before_last > 0.0 ? std::max(1.0, last / before_last) : 1.0;
        if (last * growth > budget_s) {
          study::Results skip;
          skip.Set("method", m);
          skip.Set("tol", tol);
          skip.Set("predicted_wall_s", last * growth);
          results.Append(key + ".skipped", skip);
        } else {
          try {
            const RunMeasurement r = measure(tol);
            record(m, r);
            before_last = std::exchange(last, r.wall_s);
          } catch (const std::exception& e) {
            failed(m, tol, e);
          }
        }
        bar.Update(runs_done += 1.0);
      }
    };
    for (const std::string& m : methods) {
      if (IsFixedStep(m)) {
        const double t = problem->duration_s();
        try {
          for (const RunMeasurement& r : examples::MeasureFixedStep(
                   *problem, ref, m, m == "rk4" ? 4 : 1, tolerances, std::llround(cal_per_s * t),
                   std::llround(max_per_s * t), timing)) {
            record(m, r);
          }
        } catch (const std::exception& e) {
          failed(m, 0.0, e);
        }
        bar.Update(runs_done += static_cast<double>(tolerances.size()));
      } else {
        sweep(m, [&](double tol) { return examples::MeasureSpinner(*problem, ref, m, tol, 0.0, timing); });
      }
    }
    for (const std::string& m : has_native ? natives : std::vector<std::string>()) {
      const physics::SimbodyIntegratorKind kind = physics::ParseSimbodyIntegrator(m);
      sweep(m, [&](double tol) { return examples::MeasureSimbody(*problem, ref, kind, tol, timing); });
    }

    // --- Rows, CSV and figures. ----------------------------------------------------------
    results.Set(key + ".methods", measured);
    study::CsvWriter csv(options.out_dir() / (problem->name() + ".csv"),
                            {"method_id", "tol", "step_s", "error", "rhs_evals", "steps", "wall_s",
                             "error_test_failures", "projections", "norm_drift"});
    study::Results work, wall;
    for (size_t id = 0; id < measured.size(); ++id) {
      const std::string& m = measured[id];
      for (const RunMeasurement& r : rows[m]) {
        results.Append(key + "." + m, Row(r));
        csv.AddRow({static_cast<double>(id), r.tol, r.step_s, r.error, static_cast<double>(r.rhs_evals),
                    static_cast<double>(r.steps), r.wall_s, static_cast<double>(r.error_test_failures),
                    static_cast<double>(r.projections), r.norm_drift});
      }
      using Axis = std::pair<study::Results*, const char*>;
      for (const auto& [fig, x] : {Axis{&work, "rhs_evals"}, Axis{&wall, "wall_s"}}) {
        study::Results series;
        series.Set("csv", problem->name() + ".csv");
        series.Set("x", x);
        series.Set("y", "error");
        series.Set("label", m);
        series.Set("where.method_id", static_cast<int>(id));
        fig->Append("series", series);
      }
    }
    csv.Close();
    work.Set("file", problem->name() + "_work_precision.png");
    work.Set("title", "Work-precision: " + problem->name() + " (" + ref.method + " reference)");
    work.Set("xlabel", "right-hand-side evaluations");
    wall.Set("file", problem->name() + "_wall.png");
    wall.Set("title", "Error against wall time: " + problem->name());
    wall.Set("xlabel", "wall time [s] (best of >= " + std::to_string(repeats) + " runs)");
    for (study::Results* fig : {&work, &wall}) {
      fig->Set("ylabel", "final-state error");
      fig->Set("logx", true);
      fig->Set("logy", true);
      results.Append("figures", *fig);
    }

    // --- Convergence, the peers, projection, the reference. -------------------------------
    for (const std::string& m : measured) {
      if (IsFixedStep(m)) continue;
      const examples::ConvergenceCheck check = examples::CheckConvergence(rows[m], floor);
      results.Set(key + ".convergence." + m + ".monotonic", check.monotonic);
      results.Set(key + ".convergence." + m + ".within_100x_tol", check.within_100x_tol);
      results.Set(key + ".convergence." + m + ".max_error_over_tol", check.max_error_over_tol);
    }
    if (has_native && !simbody.empty()) {
      for (const examples::RatioEntry& e : examples::BestRatioVsSimbody(sundials, simbody)) {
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
        results.Append(key + ".best_ratio_vs_simbody", entry);
      }
    } else {
      results.Set(key + ".best_ratio_note", problem->native_note());
    }
    if (problem->system().HasStateProjection()) {
      double drift = 0.0, before = 0.0, native_drift = 0.0;
      long long projections = 0;
      for (const auto& [m, list] : rows) {
        for (const RunMeasurement& r : list) {
          if (IsSundials(m) || IsFixedStep(m)) {
            drift = std::max(drift, r.norm_drift);
            before = std::max(before, r.constraint_error_before_projection);
            projections += r.projections;
          } else {
            native_drift = std::max(native_drift, r.norm_drift);
          }
        }
      }
      results.Set(key + ".projection.max_norm_drift", drift);
      results.Set(key + ".projection.max_constraint_error_before_projection", before);
      results.Set(key + ".projection.projections", projections);
      if (!simbody.empty()) results.Set(key + ".projection.simbody_final_norm_drift", native_drift);
    }
    results.Set(key + ".reference.method", ref.method);
    results.Set(key + ".reference.steps", ref.steps);
    const auto conserved = problem->conserved_quantities();
    for (size_t i = 0; i < conserved.size(); ++i) {
      results.Set(key + ".reference.conservation." + conserved[i].name, ref.conservation_errors[i]);
    }
    if (!ref.check_method.empty()) {
      results.Set(key + ".reference.check_method", ref.check_method);
      results.Set(key + ".reference.check_error", ref.check_error);
    }
    const Eigen::VectorXd x0 = problem->CreateInitialContext()->get_continuous_state_vector();
    for (const auto& [name, value] : problem->DescribeState(x0)) {
      results.Set(key + ".reference.initial_state." + name, value);
    }
    for (const auto& [name, value] : problem->DescribeState(ref.x_final)) {
      results.Set(key + ".reference.final_state." + name, value);
    }
  }
  bar.Finish();
  results.Set("study_wall_s",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - study_start).count());
  results.Write(options.out_dir(), options.name(), options.seed());
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) {
  return spinner::study::RunStudy(argc, argv, spinner::Spec(), spinner::Run);
}
