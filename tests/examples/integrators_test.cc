// Runs spinner-integrators' short variant as a user would and checks its results.json against
// truth: its results.json schema, convergence of every adaptive method on the oscillator (from
// the rows, not from the study's own booleans), the rigid body's quaternion drift with
// projection on, the reference's conservation of energy and momentum, the SPINNER hover
// problem (converging explicit methods, a steady ~9.3 rad/s spin, no restarts, no
// Simbody peer), and the output contract's exit status for bad configuration. For sweeps: the
// study.method filter (one method's rows only, at the paths a sweep reads; an unknown name
// fails naming the key), and the spinner_hover initial perturbation drawn from --seed.
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_utilities/run_study.h"

namespace {

using Json = nlohmann::json;

const std::vector<std::string> kSpinnerMethods = {
    "rk4",       "euler",     "cvode-bdf",     "cvode-adams",       "arkode-erk",
    "arkode-dp", "arkode-bs", "arkode-fehlberg45", "arkode-verner", "arkode-fehlberg78", "arkode-dirk"};
const std::vector<std::string> kSimbodyMethods = {"simbody-rk-merson", "simbody-rk-feldberg",
                                                  "simbody-cpodes-bdf"};

bool IsAdaptive(const std::string& m) { return m != "rk4" && m != "euler"; }

int RunStudy(const std::string& args) {
  const std::string binary = std::string(SPINNER_BIN_DIR) + "/spinner-integrators";
  const std::string cmd = binary + " --quiet " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::filesystem::path OutDir(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("spinner-integrators-" + name + "-" + std::to_string(getpid()));
}

// The short variant, run once per test process.
const Json& ShortResults() {
  static const Json results = [] {
    const auto out = OutDir("short");
    std::filesystem::remove_all(out);
    const int status = RunStudy("--set study.short=true --out " + out.string());
    EXPECT_EQ(status, 0);
    std::ifstream in(out / "results.json");
    if (status != 0 || !in) return Json::object();
    return Json::parse(in);
  }();
  return results;
}

Json ReadResults(const std::filesystem::path& out) {
  std::ifstream in(out / "results.json");
  return in ? Json::parse(in) : Json::object();
}

std::vector<Json> SortedByTolDescending(const Json& rows) {
  std::vector<Json> sorted(rows.begin(), rows.end());
  std::sort(sorted.begin(), sorted.end(), [](const Json& a, const Json& b) {
    return a.at("tol").get<double>() > b.at("tol").get<double>();
  });
  return sorted;
}

TEST(IntegratorsStudyTest, ResultsFollowTheSchema) {
  const Json& r = ShortResults();
  ASSERT_TRUE(r.contains("problems"));
  EXPECT_EQ(r.at("study"), "integrators");
  const std::vector<double> tolerances = r.at("tolerances").get<std::vector<double>>();
  EXPECT_EQ(tolerances.size(), 3u);
  for (const std::string problem : {"oscillator", "rigid_body", "spinner_hover"}) {
    SCOPED_TRACE(problem);
    ASSERT_TRUE(r.at("problems").contains(problem));
    const Json& p = r.at("problems").at(problem);
    std::vector<std::string> expected = kSpinnerMethods;
    if (problem == "rigid_body") {
      expected.insert(expected.end(), kSimbodyMethods.begin(), kSimbodyMethods.end());
    }
    EXPECT_EQ(p.at("methods").get<std::vector<std::string>>(), expected);
    EXPECT_FALSE(p.contains("failures")) << p.at("failures").dump();
    for (const std::string& m : expected) {
      SCOPED_TRACE(m);
      ASSERT_TRUE(p.contains(m) && p.at(m).is_array() && !p.at(m).empty());
      if (IsAdaptive(m)) {
        EXPECT_EQ(p.at(m).size(), tolerances.size());
      }
      for (const Json& row : p.at(m)) {
        for (const char* key : {"tol", "error", "rhs_evals", "steps", "wall_s"}) {
          ASSERT_TRUE(row.contains(key) && row.at(key).is_number()) << key << " in " << row.dump();
        }
        EXPECT_GT(row.at("tol").get<double>(), 0.0);
        EXPECT_GE(row.at("error").get<double>(), 0.0);
        EXPECT_GT(row.at("rhs_evals").get<long long>(), 0);
        EXPECT_GT(row.at("steps").get<long long>(), 0);
        EXPECT_GT(row.at("wall_s").get<double>(), 0.0);
        if (!IsAdaptive(m)) {
          EXPECT_GT(row.at("step_s").get<double>(), 0.0);
        }
      }
    }
  }
  const Json& ratios = r.at("problems").at("rigid_body").at("best_ratio_vs_simbody");
  ASSERT_EQ(ratios.size(), tolerances.size());
  for (const Json& e : ratios) {
    EXPECT_TRUE(std::count(tolerances.begin(), tolerances.end(), e.at("tol").get<double>()) == 1);
    const std::string native = e.at("simbody_method");
    EXPECT_TRUE(std::count(kSimbodyMethods.begin(), kSimbodyMethods.end(), native) == 1);
    if (e.contains("ratio")) {
      EXPECT_GT(e.at("ratio").get<double>(), 0.0);
      const std::string spinner = e.at("spinner_method");
      EXPECT_TRUE(spinner.rfind("cvode-", 0) == 0 || spinner.rfind("arkode-", 0) == 0) << spinner;
      EXPECT_LE(e.at("spinner_error").get<double>(), e.at("simbody_error").get<double>());
    } else {
      EXPECT_TRUE(e.contains("note"));
    }
  }
  EXPECT_FALSE(r.at("problems").at("oscillator").contains("best_ratio_vs_simbody"));
  EXPECT_FALSE(r.at("problems").at("spinner_hover").contains("best_ratio_vs_simbody"));
  EXPECT_EQ(r.at("figures").size(), 6u);
}

TEST(IntegratorsStudyTest, OscillatorErrorFallsWithToleranceAndStaysWithin100x) {
  const Json& p = ShortResults().at("problems").at("oscillator");
  EXPECT_EQ(p.at("reference").at("method"), "closed form");
  for (const std::string& m : kSpinnerMethods) {
    if (!IsAdaptive(m)) continue;
    SCOPED_TRACE(m);
    const std::vector<Json> rows = SortedByTolDescending(p.at(m));
    for (size_t k = 0; k < rows.size(); ++k) {
      const double tol = rows[k].at("tol"), error = rows[k].at("error");
      EXPECT_LE(error, 100.0 * tol) << "tol " << tol;
      if (k > 0) {
        EXPECT_LT(error, rows[k - 1].at("error").get<double>()) << "tol " << tol;
      }
    }
    EXPECT_TRUE(p.at("convergence").at(m).at("monotonic").get<bool>());
    EXPECT_TRUE(p.at("convergence").at(m).at("within_100x_tol").get<bool>());
  }
  // The fixed-step rk4 aims its step at each tolerance: measured 0.88-0.99 of it (the study
  // is deterministic); within half and twice.
  for (const Json& row : p.at("rk4")) {
    EXPECT_LT(row.at("error").get<double>(), 2.0 * row.at("tol").get<double>());
    EXPECT_GT(row.at("error").get<double>(), 0.44 * row.at("tol").get<double>());
  }
}

TEST(IntegratorsStudyTest, RigidBodyQuaternionStaysNormalizedAndReferenceConserves) {
  const Json& p = ShortResults().at("problems").at("rigid_body");
  // Measured 2.2e-16 (one ulp) for every method: normalized to rounding, a few ulps allowed.
  EXPECT_LT(p.at("projection").at("max_norm_drift").get<double>(), 1e-15);
  EXPECT_GT(p.at("projection").at("projections").get<long long>(), 0);
  for (const std::string& m : kSpinnerMethods) {
    for (const Json& row : p.at(m)) {
      EXPECT_LT(row.at("norm_drift").get<double>(), 1e-15) << m;
      EXPECT_GT(row.at("projections").get<long long>(), 0) << m;
    }
  }
  const Json& ref = p.at("reference");
  // Relative drift of the conserved quantities: measured 5.8e-16, 2.3e-15 and 0; bound 2x.
  for (const char* q : {"kinetic_energy", "angular_momentum_world", "linear_momentum_world"}) {
    EXPECT_LT(ref.at("conservation").at(q).get<double>(), 5e-15) << q;
  }
  // An independent method at the same tight tolerance agrees with the reference: measured
  // 4.1e-14 at rtol 1e-13.
  EXPECT_LT(ref.at("check_error").get<double>(), 1e-13);
  // And every accurate method agrees with it: the tightest Spinner DP run is near its tol
  // (measured 0.21 of it; bound 2x).
  const std::vector<Json> dp = SortedByTolDescending(p.at("arkode-dp"));
  EXPECT_LT(dp.back().at("error").get<double>(), 0.42 * dp.back().at("tol").get<double>());
}

TEST(IntegratorsStudyTest, SpinnerHoverConvergesSpinsSteadilyAndStaysNormalized) {
  const Json& p = ShortResults().at("problems").at("spinner_hover");
  // The explicit ARKODE methods: the error falls as the tolerance tightens, within 6x of it
  // (measured at most 2.68x, arkode-bs at 1e-4; bound 2x).
  for (const std::string m :
       {"arkode-erk", "arkode-dp", "arkode-bs", "arkode-fehlberg45", "arkode-verner", "arkode-fehlberg78"}) {
    SCOPED_TRACE(m);
    const std::vector<Json> rows = SortedByTolDescending(p.at(m));
    ASSERT_EQ(rows.size(), 3u);
    for (size_t k = 0; k < rows.size(); ++k) {
      const double tol = rows[k].at("tol"), error = rows[k].at("error");
      EXPECT_GT(error, 0.0) << "tol " << tol;
      EXPECT_LE(error, 6.0 * tol) << "tol " << tol;
      if (k > 0) {
        EXPECT_LT(error, rows[k - 1].at("error").get<double>()) << "tol " << tol;
      }
    }
  }
  // Every method reaches the end (the largest error measured: 1.6e-3, cvode-bdf at 1e-4; bound
  // 2x); no events, so no restarts; the quaternion stays unit (2.2e-16 measured).
  for (const std::string& m : kSpinnerMethods) {
    SCOPED_TRACE(m);
    for (const Json& row : p.at(m)) {
      EXPECT_LT(row.at("error").get<double>(), 3.2e-3) << row.dump();
      EXPECT_EQ(row.at("reinitializations").get<long long>(), 0);
      EXPECT_LT(row.at("norm_drift").get<double>(), 1e-15);
      EXPECT_GT(row.at("projections").get<long long>(), 0);
    }
  }
  EXPECT_LT(p.at("projection").at("max_norm_drift").get<double>(), 1e-15);
  // The reference: spinning at the paper's 9.3 rad/s (30 mm plates; a calibration of the plate
  // fit) -- measured 9.2518 (-0.52 %), tolerance 2x -- and steady: level, at the set altitude,
  // the spin unchanged from the start. Measured: check error 3.6e-14, spin change 5.2e-7 rad/s,
  // tilt 4.7e-6 rad, altitude 1 + 2.4e-9 m, offset 1.4e-5 m; bounds 2x.
  const Json& ref = p.at("reference");
  EXPECT_LT(ref.at("check_error").get<double>(), 1e-13);
  const Json& x0 = ref.at("initial_state");
  const Json& x1 = ref.at("final_state");
  EXPECT_NEAR(x1.at("yaw_rate_rad_s").get<double>(), 9.3, 0.1);
  EXPECT_NEAR(x1.at("yaw_rate_rad_s").get<double>(), x0.at("yaw_rate_rad_s").get<double>(), 1e-6);
  EXPECT_LT(x1.at("tilt_rad").get<double>(), 1e-5);
  EXPECT_NEAR(x1.at("altitude_m").get<double>(), 1.0, 5e-9);
  EXPECT_LT(x1.at("horizontal_offset_m").get<double>(), 3e-5);
  // The rotors near Eq. 5's hover speed sqrt(m g / (3 k_t)) = 16,331 rpm (Table II's m, k_t);
  // the richer plant trims at 16,310.7 (-20.3); tolerance 2x.
  EXPECT_NEAR(x1.at("rotor_rpm_mean").get<double>(), std::sqrt(1.15 * 9.81 / (3.0 * 1.41e-8)), 41.0);
  // No native peer, and the results say why.
  EXPECT_NE(p.at("best_ratio_note").get<std::string>().find("no Simbody peer"), std::string::npos);
}

TEST(IntegratorsStudyTest, WritesCsvAndPlots) {
  const auto out = OutDir("plot");
  std::filesystem::remove_all(out);
  ASSERT_EQ(RunStudy("--set study.short=true --set problems.rigid_body.enabled=false "
                     "--set problems.spinner_hover.enabled=false "
                     "--set short.tolerances=[1e-3] --out " + out.string()),
            0);
  std::ifstream csv(out / "oscillator.csv");
  ASSERT_TRUE(csv.good());
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.rfind("method_id,tol,step_s,error,rhs_evals,steps,wall_s", 0), 0u) << header;
  int lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_GE(lines, 8 + 2);  // 8 adaptive methods at one tolerance, rk4, euler
  const char* source = std::getenv("SPINNER_SOURCE_DIR");
  if (source == nullptr || std::system("/usr/bin/python3 -c 'import matplotlib' 2>/dev/null") != 0) {
    GTEST_SKIP() << "no SPINNER_SOURCE_DIR or no matplotlib for /usr/bin/python3";
  }
  const std::string plot = "/usr/bin/python3 " + std::string(source) + "/tools/plot_study.py " +
                           out.string() + " >/dev/null 2>&1";
  ASSERT_EQ(std::system(plot.c_str()), 0);
  EXPECT_TRUE(std::filesystem::exists(out / "oscillator_work_precision.png"));
  EXPECT_TRUE(std::filesystem::exists(out / "oscillator_wall.png"));
}

TEST(IntegratorsStudyTest, MethodFilterRunsOnlyThatMethodOnEveryProblem) {
  const auto out = OutDir("method");
  std::filesystem::remove_all(out);
  ASSERT_EQ(RunStudy("--set study.short=true --set short.tolerances=[1e-4] --set study.method=arkode-dp --out " +
                     out.string()),
            0);
  const Json r = ReadResults(out);
  EXPECT_EQ(r.at("method"), "arkode-dp");
  for (const std::string problem : {"oscillator", "rigid_body", "spinner_hover"}) {
    SCOPED_TRACE(problem);
    const Json& p = r.at("problems").at(problem);
    EXPECT_EQ(p.at("methods"), Json::array({"arkode-dp"}));
    for (const std::string& m : kSpinnerMethods) EXPECT_EQ(p.contains(m), m == "arkode-dp") << m;
    for (const std::string& m : kSimbodyMethods) EXPECT_FALSE(p.contains(m)) << m;
    // The paths a sweep reads: problems.<problem>.arkode-dp.0.{error, rhs_evals, steps, wall_s}.
    ASSERT_EQ(p.at("arkode-dp").size(), 1u);
    const Json& row = p.at("arkode-dp").at(0);
    EXPECT_EQ(row.at("tol").get<double>(), 1e-4);
    EXPECT_GT(row.at("rhs_evals").get<long long>(), 0);
    EXPECT_GT(row.at("steps").get<long long>(), 0);
    EXPECT_GT(row.at("wall_s").get<double>(), 0.0);
    EXPECT_LE(row.at("error").get<double>(), 6.0 * 1e-4);  // as in the full sweep's bounds
  }
  // The rigid body has a Simbody peer, but none ran: no ratios, and a note that says so.
  const Json& body = r.at("problems").at("rigid_body");
  EXPECT_FALSE(body.contains("best_ratio_vs_simbody"));
  EXPECT_NE(body.at("best_ratio_note").get<std::string>().find("study.method"), std::string::npos);
  // A Simbody method runs only where there is a peer.
  const auto native = OutDir("method-native");
  std::filesystem::remove_all(native);
  ASSERT_EQ(RunStudy("--set study.short=true --set short.tolerances=[1e-4] --set problems.oscillator.enabled=false "
                     "--set problems.spinner_hover.enabled=false --set study.method=simbody-rk-merson --out " +
                     native.string()),
            0);
  const Json n = ReadResults(native).at("problems").at("rigid_body");
  EXPECT_EQ(n.at("methods"), Json::array({"simbody-rk-merson"}));
  EXPECT_EQ(n.at("simbody-rk-merson").size(), 1u);
  EXPECT_FALSE(n.contains("arkode-dp"));
  std::filesystem::remove_all(out);
  std::filesystem::remove_all(native);
}

TEST(IntegratorsStudyTest, UnknownOrDisabledMethodExitsWithStatus2NamingTheKey) {
  const std::string out = "--out " + OutDir("bad-method").string();
  const auto err = OutDir("bad-method.stderr");
  EXPECT_EQ(::spinner::testing::RunStudyBinary("spinner-integrators", out + " --set study.method=rk5", err), 2);
  const std::string unknown = ::spinner::testing::ReadFile(err);
  EXPECT_NE(unknown.find("'study.method'"), std::string::npos) << unknown;
  for (const char* valid : {"all", "rk4", "cvode-bdf", "arkode-dirk", "simbody-cpodes-bdf"}) {
    EXPECT_NE(unknown.find(valid), std::string::npos) << valid << " in " << unknown;  // the valid names
  }
  EXPECT_EQ(std::count(unknown.begin(), unknown.end(), '\n'), 1) << unknown;  // one line
  EXPECT_EQ(::spinner::testing::RunStudyBinary("spinner-integrators",
                                               out + " --set study.method=rk4 --set integrators.rk4=false", err),
            2);
  EXPECT_NE(::spinner::testing::ReadFile(err).find("'study.method'"), std::string::npos);
  std::filesystem::remove(err);
}

// spinner_hover alone, arkode-verner at 1e-8, its initial state perturbed (`perturbation`
// holds --set arguments) and drawn from `seed`.
Json HoverCase(const std::string& name, int seed, const std::string& perturbation) {
  const auto out = OutDir(name);
  std::filesystem::remove_all(out);
  const int status = RunStudy("--set study.short=true --set short.tolerances=[1e-8] --set study.method=arkode-verner "
                              "--set problems.oscillator.enabled=false --set problems.rigid_body.enabled=false " +
                              perturbation + " --seed " + std::to_string(seed) + " --out " + out.string());
  EXPECT_EQ(status, 0);
  Json p = ReadResults(out)["problems"]["spinner_hover"];
  std::filesystem::remove_all(out);
  return p;
}

TEST(IntegratorsStudyTest, SpinnerHoverInitialPerturbationFollowsTheSeed) {
  const std::string key = " --set problems.spinner_hover.initial_perturbation.";
  const std::string all = key + "position_m=0.05" + key + "velocity_m_s=0.1" + key + "attitude_rad=0.05" + key +
                          "rate_rad_s=0.2";
  const Json a = HoverCase("seed3", 3, all), b = HoverCase("seed3-again", 3, all), c = HoverCase("seed4", 4, all);
  ASSERT_TRUE(a.contains("arkode-verner") && b.contains("arkode-verner") && c.contains("arkode-verner"));
  // The same seed: the same problem, to the bit (the wall time aside).
  for (const char* f : {"error", "rhs_evals", "steps"}) {
    EXPECT_EQ(a.at("arkode-verner").at(0).at(f), b.at("arkode-verner").at(0).at(f)) << f;
  }
  EXPECT_EQ(a.at("reference").at("initial_state"), b.at("reference").at("initial_state"));
  EXPECT_EQ(a.at("reference").at("final_state"), b.at("reference").at("final_state"));
  // Another seed: another initial state, final state and error.
  EXPECT_NE(a.at("reference").at("initial_state"), c.at("reference").at("initial_state"));
  EXPECT_NE(a.at("reference").at("final_state").at("altitude_m"), c.at("reference").at("final_state").at("altitude_m"));
  EXPECT_NE(a.at("arkode-verner").at(0).at("error"), c.at("arkode-verner").at(0).at("error"));
  for (const Json* p : {&a, &c}) {
    const Json& x0 = p->at("reference").at("initial_state");
    // Perturbed: off the trim (1 m, level, at rest, w_B = (0, 0, 9.25)) by about the sigmas
    // (seed 3: altitude 0.944 m, offset 0.094 m, speed 0.29 m/s, tilt 0.116 rad, roll-pitch
    // rate 0.11 rad/s), within 5 sigma.
    EXPECT_GT(std::abs(x0.at("altitude_m").get<double>() - 1.0) + x0.at("horizontal_offset_m").get<double>(), 1e-3);
    EXPECT_GT(x0.at("speed_m_s").get<double>(), 1e-3);
    EXPECT_GT(x0.at("tilt_rad").get<double>(), 1e-3);
    EXPECT_GT(x0.at("roll_pitch_rate_rad_s").get<double>(), 1e-3);
    EXPECT_LT(x0.at("horizontal_offset_m").get<double>(), 5 * 0.05 * std::sqrt(2.0));
    EXPECT_LT(x0.at("tilt_rad").get<double>(), 5 * 0.05 * std::sqrt(2.0));
    // The reference starts from the same perturbed state: a tight run agrees with it to about
    // its tolerance, not to the perturbation's 0.05 (measured 4.0e-10 and 1.05e-9 at 1e-8 on
    // seeds 3 and 4, check errors 1.4e-14 and 9.4e-15; bounds about 2x).
    EXPECT_LT(p->at("arkode-verner").at(0).at("error").get<double>(), 2e-9);
    EXPECT_LT(p->at("reference").at("check_error").get<double>(), 1e-13);
  }
}

TEST(IntegratorsStudyTest, UnperturbedHoverIgnoresTheSeedAndEachSigmaMovesItsOwnPart) {
  // No perturbation (the default): the trim exactly, whatever --seed says.
  const Json p = HoverCase("unperturbed-seed7", 7, "");
  const Json& x0 = p.at("reference").at("initial_state");
  EXPECT_EQ(x0.at("altitude_m").get<double>(), 1.0);
  EXPECT_EQ(x0.at("horizontal_offset_m").get<double>(), 0.0);
  EXPECT_EQ(x0.at("speed_m_s").get<double>(), 0.0);
  EXPECT_EQ(x0.at("tilt_rad").get<double>(), 0.0);
  EXPECT_EQ(x0, HoverCase("unperturbed-seed1", 1, "").at("reference").at("initial_state"));
  // Only position_m: the position moves, the attitude and velocities stay the trim's.
  const Json pos =
      HoverCase("position-only", 3, " --set problems.spinner_hover.initial_perturbation.position_m=0.05");
  const Json& xp = pos.at("reference").at("initial_state");
  EXPECT_GT(std::abs(xp.at("altitude_m").get<double>() - 1.0) + xp.at("horizontal_offset_m").get<double>(), 1e-3);
  for (const char* f : {"speed_m_s", "tilt_rad", "roll_pitch_rate_rad_s", "yaw_rate_rad_s", "rotor_rpm_mean",
                        "altitude_integral_m_s"}) {
    EXPECT_EQ(xp.at(f), x0.at(f)) << f;
  }
}

TEST(IntegratorsStudyTest, BadConfigurationExitsWithStatus2) {
  const std::string out = "--out " + OutDir("bad").string();
  EXPECT_EQ(RunStudy(out + " --set study.shortt=true"), 2);
  EXPECT_EQ(RunStudy(out + " --set integrators.rk5=true"), 2);
  EXPECT_EQ(RunStudy(out + " --set study.repeats=0"), 2);
  EXPECT_EQ(RunStudy(out + " --set study.tolerances=[1e-3,2]"), 2);
  EXPECT_EQ(RunStudy(out + " --set reference.integrator=rk4"), 2);
  EXPECT_EQ(RunStudy(out + " --set problems.rigid_body.w0_body_rad_s=[1,2]"), 2);
  EXPECT_EQ(RunStudy(out + " --set problems.spinner_hover.settle_s=-1"), 2);
  EXPECT_EQ(RunStudy(out + " --set problems.spinner_hover.initial_perturbation.position_m=-0.1"), 2);
  EXPECT_EQ(RunStudy(out + " --set spinner.airframe.mass_kg=-1"), 2);
  EXPECT_EQ(RunStudy("--help"), 0);
}

}  // namespace
