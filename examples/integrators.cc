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
// peer (problems.spinner_hover.best_ratio_note) and no events (reinitializations 0). A
// method's tighter tolerances are skipped (problems.NAME.skipped) once a run is predicted to
// exceed study.max_run_wall_s; solver failures go to problems.NAME.failures
// (examples/support/integrator_sweep.h).
//
// For sweeps (one process per case): study.method = one method's name runs only it (on every
// enabled problem; a Simbody one only where there is a peer), `all` (the default) every enabled
// one. problems.spinner_hover.initial_perturbation (1 sigma per axis, zero by default) offsets
// the hover's initial state -- and so its reference -- by normal draws seeded with --seed.
//
// results.json: `method` (study.method); per problem NAME:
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
#include <memory>
#include <string>
#include <vector>

#include "examples/support/integration_problems.h"
#include "examples/support/integrator_sweep.h"
#include "examples/support/spinner_config.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/study_options.h"

namespace spinner {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;

constexpr const char* kStudyYaml = R"(study:
  short: false            # the CI variant: short.* replaces tolerances, repeats and durations
  repeats: 3              # wall time = best of at least this many runs...
  min_timing_s: 0.1       # ...repeated until they took this long together (short runs are noisy)
  tolerances: [1.0e-3, 1.0e-4, 1.0e-5, 1.0e-6, 1.0e-7, 1.0e-8, 1.0e-9, 1.0e-10]
  roundoff_floor: 1.0e-11 # convergence checks: errors below this are round-off
  max_run_wall_s: 5.0     # skip a method's tighter tolerances once a run would take longer
  method: all             # or one name of integrators.* / simbody_integrators.*: only it runs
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
    initial_perturbation: # 1 sigma, each axis, drawn from --seed (0: the trim exactly)
      position_m: 0.0
      velocity_m_s: 0.0
      attitude_rad: 0.0   # a body-frame rotation vector
      rate_rad_s: 0.0     # body rates
)";

const study::StudySpec kSpec{
    "integrators",
    "Integrator accuracy study: error, right-hand-side evaluations, steps and wall time of every integrator at "
    "every tolerance, on a harmonic oscillator (closed form), a torque-free asymmetric rigid body (a Simbody body in "
    "Spinner's Simulator, against Simbody's own integrators) and the SPINNER vehicle spinning in hover under its "
    "hover controller.",
    std::string(physics::DefaultSpinnerYaml()) + kStudyYaml};

// The enabled ones of a map of booleans, in the order of the defaults; each must be in `known`.
std::vector<std::string> VisitEnabled(study::Archive* a, const std::string& map,
                                      const std::vector<std::string>& known) {
  std::vector<std::string> names;
  for (const std::string& name : a->config().Sub(map).Keys()) {
    bool enabled = false;
    a->Visit(map + "." + name, &enabled);
    a->Require(map + "." + name, std::find(known.begin(), known.end(), name) != known.end(),
               "is not a known integrator");
    if (enabled) names.push_back(name);
  }
  return names;
}

struct IntegratorsConfig {
  bool short_run = false;
  std::string method = "all";
  examples::SweepOptions sweep;
  double roundoff_floor = 0;
  examples::ReferenceOptions reference;
  bool oscillator_on = true, rigid_body_on = true, hover_on = true;
  examples::OscillatorParams oscillator;
  examples::RigidBodyParams rigid_body;
  examples::SpinnerHoverParams hover;

  void Serialize(study::Archive* a) {
    examples::VisitSpinner(a, &hover.vehicle);
    study::Archive s = a->Sub("study"), sh = a->Sub("short");
    std::vector<double> tolerances, short_tolerances;
    int repeats = 0, short_repeats = 0;
    double min_timing_s = 0, short_s = 0, short_hover_s = 0;
    const study::Range tolerance{0.0, 1.0, true, true};
    s.Visit("short", &short_run);
    s.Visit("repeats", &repeats, Between(1, 1000));
    s.Visit("min_timing_s", &min_timing_s, NonNegative(100.0));
    s.Visit("tolerances", &tolerances, tolerance, study::Lengths(1, 32));
    s.Visit("roundoff_floor", &roundoff_floor, Positive(1e-3));
    s.Visit("max_run_wall_s", &sweep.max_run_wall_s, Positive(1e4));
    sh.Visit("tolerances", &short_tolerances, tolerance, study::Lengths(1, 32));
    sh.Visit("repeats", &short_repeats, Between(1, 1000));
    sh.Visit("duration_s", &short_s, Positive(1e3));
    sh.Visit("spinner_hover_duration_s", &short_hover_s, Positive(1e3));
    sweep.tolerances = short_run ? short_tolerances : tolerances;
    std::sort(sweep.tolerances.rbegin(), sweep.tolerances.rend());  // loosest first
    sweep.timing.repeats = short_run ? short_repeats : repeats;
    sweep.timing.min_total_s = short_run ? 0.0 : min_timing_s;
    const std::vector<std::string> native_names = {"simbody-rk-merson", "simbody-rk-feldberg", "simbody-cpodes-bdf"};
    sweep.methods = VisitEnabled(a, "integrators", systems::IntegratorNames());
    sweep.natives = VisitEnabled(a, "simbody_integrators", native_names);
    std::vector<std::string> method_names = {"all"};
    method_names.insert(method_names.end(), systems::IntegratorNames().begin(), systems::IntegratorNames().end());
    method_names.insert(method_names.end(), native_names.begin(), native_names.end());
    s.Visit("method", &method, method_names);
    if (method != "all") {  // only that one, which its map must not switch off
      const auto only = [this](std::vector<std::string>* names) {
        names->erase(std::remove_if(names->begin(), names->end(), [this](const std::string& n) { return n != method; }),
                     names->end());
      };
      only(&sweep.methods);
      only(&sweep.natives);
      s.Require("method", sweep.methods.size() + sweep.natives.size() == 1,
                "names a method switched off by its integrators.* or simbody_integrators.* entry");
    }
    a->Visit("fixed_step.calibration_steps_per_s", &sweep.calibration_steps_per_s, Positive(1e6));
    a->Visit("fixed_step.max_steps_per_s", &sweep.max_steps_per_s, Positive(1e8));
    std::vector<std::string> sundials;
    for (const std::string& m : systems::IntegratorNames()) {
      if (examples::IsSundialsMethod(m)) sundials.push_back(m);
    }
    study::Archive r = a->Sub("reference");
    r.Visit("integrator", &reference.integrator, sundials);
    sundials.push_back("");
    r.Visit("check_integrator", &reference.check_integrator, sundials);  // or none
    r.Visit("rtol", &reference.rtol, Positive(1e-3));
    study::Archive o = a->Sub("problems.oscillator");
    o.Visit("enabled", &oscillator_on);
    o.Visit("duration_s", &oscillator.duration_s, Positive(1e4));
    o.Visit("mass_kg", &oscillator.mass_kg, Positive(1e3));
    o.Visit("stiffness_n_m", &oscillator.stiffness_n_m, Positive(1e6));
    o.Visit("damping_n_s_m", &oscillator.damping_n_s_m, NonNegative(1e4));
    o.Visit("x0_m", &oscillator.x0_m, Between(-1e3, 1e3));
    o.Visit("v0_m_s", &oscillator.v0_m_s, Between(-1e3, 1e3));
    study::Archive b = a->Sub("problems.rigid_body");
    b.Visit("enabled", &rigid_body_on);
    b.Visit("duration_s", &rigid_body.duration_s, Positive(1e4));
    b.Visit("mass_kg", &rigid_body.mass_kg, Positive(1e3));
    b.Visit("inertia_kg_m2", &rigid_body.inertia_kg_m2, Positive(1e3));
    b.Visit("w0_body_rad_s", &rigid_body.w0_body_rad_s, Between(-1e3, 1e3));
    b.Require("w0_body_rad_s", rigid_body.w0_body_rad_s.norm() > 0.0, "must be non-zero");
    b.Visit("rotation_vector0_rad", &rigid_body.rotation_vector0_rad, Between(-10.0, 10.0));
    b.Visit("p0_m", &rigid_body.p0_m, Between(-1e3, 1e3));
    b.Visit("v0_m_s", &rigid_body.v0_m_s, Between(-1e3, 1e3));
    study::Archive h = a->Sub("problems.spinner_hover");
    h.Visit("enabled", &hover_on);
    h.Visit("duration_s", &hover.duration_s, Positive(1e4));
    h.Visit("altitude_m", &hover.altitude_m, Positive(100.0));
    h.Visit("steady_spin", &hover.steady_spin);
    h.Visit("yaw_rate_rad_s", &hover.yaw_rate_rad_s, Between(-300.0, 300.0));
    h.Require("yaw_rate_rad_s", hover.steady_spin || hover.yaw_rate_rad_s != 0.0, "must be non-zero");
    h.Visit("settle_s", &hover.settle_s, NonNegative(1e3));
    examples::HoverPerturbation& d = hover.initial_perturbation;
    study::Archive hp = h.Sub("initial_perturbation");
    hp.Visit("position_m", &d.position_m, NonNegative(0.5));
    hp.Visit("velocity_m_s", &d.velocity_m_s, NonNegative(5.0));
    hp.Visit("attitude_rad", &d.attitude_rad, NonNegative(0.5));
    hp.Visit("rate_rad_s", &d.rate_rad_s, NonNegative(10.0));
    if (short_run) {  // the CI variant: short.* replaces the durations
      oscillator.duration_s = rigid_body.duration_s = short_s;
      hover.duration_s = short_hover_s;
    }
  }
};

void Run(const study::StudyOptions& options, const IntegratorsConfig& c, study::Results* results) {
  const auto study_start = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<examples::IntegrationProblem>> problems;
  if (c.oscillator_on) problems.push_back(examples::MakeOscillatorProblem(c.oscillator));
  if (c.rigid_body_on) problems.push_back(examples::MakeRigidBodyProblem(c.rigid_body));
  if (c.hover_on) {
    examples::SpinnerHoverParams hover = c.hover;
    hover.seed = options.seed();  // draws the initial perturbation, if any
    problems.push_back(examples::MakeSpinnerHoverProblem(hover));
  }
  results->Set("short", c.short_run);
  results->Set("method", c.method);
  results->Set("tolerances", c.sweep.tolerances);
  results->Set("repeats", c.sweep.timing.repeats);
  results->Set("min_timing_s", c.sweep.timing.min_total_s);
  const examples::SweepOptions& s = c.sweep;
  const double total_runs = static_cast<double>(problems.size() * (s.methods.size() + s.natives.size()) *
                                                s.tolerances.size());
  study::ProgressBar bar("integrators (runs)", total_runs, !options.quiet());
  double runs_before = 0.0, runs_here = 0.0;
  for (const auto& problem : problems) {
    const examples::ReferenceSolution ref = problem->CalcReference(c.reference);
    const examples::ProblemSweep sweep =
        examples::SweepProblem(*problem, ref, s, [&](double done) { bar.Update(runs_before + (runs_here = done)); });
    runs_before += runs_here;
    examples::ReportSweep(results, options.out_dir(), *problem, ref, sweep, c.roundoff_floor, s.timing.repeats);
  }
  bar.Finish();
  results->Set("study_wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - study_start).count());
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
