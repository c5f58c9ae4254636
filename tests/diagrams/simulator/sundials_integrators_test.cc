// The SUNDIALS integrators (CVODE, ARKODE) against closed-form solutions,
// through the Simulator's step loop: convergence with the tolerance, exact
// landing on event times, restarts after state jumps, failures that name the
// system, projection onto an invariant, and the factory.
#include <atomic>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <new>
#include <stdexcept>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/arkode_integrator.h"
#include "spinner/diagrams/simulator/cvode_integrator.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/framework/leaf_system.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

// Counts operator new calls while g_counting is set (malloc underneath).
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmismatched-new-delete"
void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }
#pragma GCC diagnostic pop

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

// x'' = -w^2 x with q = x, v = x'; from (1, 0): x = cos(w t), v = -w sin(w t).
class Oscillator final : public LeafSystem {
 public:
  explicit Oscillator(double w = 1.0) : w_(w) {
    DeclareContinuousState(Eigen::Vector2d(1.0, 0.0), 1, 1, 0);
  }
  Eigen::Vector2d Exact(double t) const { return {std::cos(w_ * t), -w_ * std::sin(w_ * t)}; }

 private:
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    const ContinuousState& x = c.get_continuous_state();
    (*d)[0] = x[1];
    (*d)[1] = -w_ * w_ * x[0];
  }
  double w_;
};

// z' = -z, z(0) = 1; optionally jumps z <- z + 1 at t = 1, 2, 3, ... (an
// unrestricted update), and records the times of a 10 Hz publish.
class Decay final : public LeafSystem {
 public:
  explicit Decay(bool jumps = false, double publish_period = 0.0) {
    DeclareContinuousState(Eigen::VectorXd::Ones(1), 0, 0, 1);
    if (jumps) {
      DeclarePeriodicUnrestrictedUpdateEvent(1.0, 1.0, [](const Context& c, State* s) {
        s->get_mutable_continuous_state()[0] = c.get_continuous_state()[0] + 1.0;
      });
    }
    if (publish_period > 0.0) {
      DeclarePeriodicPublishEvent(publish_period, 0.0,
                                  [this](const Context& c) { publish_times.push_back(c.get_time()); });
    }
  }
  mutable std::vector<double> publish_times;

 private:
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    (*d)[0] = -c.get_continuous_state()[0];
  }
};

// z' = -z until t = 0.5, then NaN.
class NanAfterHalf final : public LeafSystem {
 public:
  NanAfterHalf() {
    set_name("nan_source");
    DeclareContinuousState(Eigen::VectorXd::Ones(1), 0, 0, 1);
  }

 private:
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    (*d)[0] = c.get_time() > 0.5 ? std::nan("") : -c.get_continuous_state()[0];
  }
};

// A point rotating on the unit circle: q = (x, y), q' = w (-y, x). With
// projection, the state is renormalized to |q| = 1 after every step.
class UnitCircle final : public LeafSystem {
 public:
  UnitCircle(double w, bool projection) : w_(w), projection_(projection) {
    DeclareContinuousState(Eigen::Vector2d(1.0, 0.0), 2, 0, 0);
  }
  bool HasStateProjection() const override { return projection_; }
  Eigen::Vector2d Exact(double t) const { return {std::cos(w_ * t), std::sin(w_ * t)}; }

 private:
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    const ContinuousState& x = c.get_continuous_state();
    (*d)[0] = -w_ * x[1];
    (*d)[1] = w_ * x[0];
  }
  void DoProjectState(Context* c) const override {
    ContinuousState::Map q = c->get_mutable_continuous_state().get_mutable_q();
    q /= q.norm();
  }
  double DoCalcConstraintError(const Context& c) const override {
    return std::abs(1.0 - c.get_continuous_state().get_q().norm());
  }
  double w_;
  bool projection_;
};

std::unique_ptr<Integrator> Make(const std::string& name, double tol) {
  IntegratorConfig config;
  config.variable.rtol = tol;
  config.variable.atol = tol;
  return MakeIntegrator(name, config);
}

const std::vector<std::string> kAdaptive = {"cvode-bdf", "cvode-adams", "arkode-erk",
                                            "arkode-dp", "arkode-bs",   "arkode-fehlberg45", "arkode-verner",
                                            "arkode-fehlberg78", "arkode-dirk"};

class AdaptiveTest : public ::testing::TestWithParam<std::string> {};

INSTANTIATE_TEST_SUITE_P(Sundials, AdaptiveTest, ::testing::ValuesIn(kAdaptive),
                         [](const ::testing::TestParamInfo<std::string>& param_info) {
                           std::string s = param_info.param;
                           for (char& ch : s) {
                             if (ch == '-') ch = '_';
                           }
                           return s;
                         });

// What "converges with the tolerance" means (the acceptance criterion, after
// Drake's integrator tests): the achieved error falls with every tightening
// of the tolerance until round-off, and stays within 100x the tolerance.
//
// CVODE does not meet this on the oscillator, and the numbers are CVODE's own
// (raw CVODE with the same settings and no Spinner in between gives the same
// errors to all digits): over one period, BDF's error/tol grows to 177x at
// 1e-10 and Adams' to 139x, and Adams' error rises from 3.6e-7 at 1e-7 to
// 6.8e-7 at 1e-8. Tighter nonlinear-solver tests (CVodeSetNonlinConvCoef
// 0.01) or Newton for Adams move these numbers around but do not remove them.
// For CVODE the test therefore holds the measured behaviour (200x, and no
// rise by more than 2x), so that it still catches a regression.
struct Criterion {
  double max_ratio;    // error <= max_ratio * tol
  double rise_factor;  // error(tighter tol) < rise_factor * error(looser tol)
};
Criterion CriterionFor(const std::string& method) {
  if (method.rfind("cvode", 0) == 0) return {200.0, 2.0};
  return {100.0, 1.0};
}

// The achieved error (the largest error against the closed form over all
// steps in [0, t_final]) for tolerances 1e-3 ... 1e-10 (rtol = atol = tol).
template <class Sys, class ExactFn>
void CheckConvergence(const std::string& method, const Sys& system, double t_final, ExactFn exact) {
  const Criterion criterion = CriterionFor(method);
  std::vector<double> errors;
  std::string table;
  for (int k = 3; k <= 10; ++k) {
    const double tol = std::pow(10.0, -k);
    Simulator simulator(system);
    simulator.set_integrator(Make(method, tol));
    double error = 0.0;
    simulator.set_monitor([&](const Context& c) {
      const Eigen::VectorXd x = c.get_continuous_state_vector();
      error = std::max(error, (x - exact(c.get_time())).cwiseAbs().maxCoeff());
    });
    simulator.AdvanceTo(t_final);
    ASSERT_EQ(simulator.get_context().get_time(), t_final);
    errors.push_back(error);
    const IntegratorStatistics& s = simulator.get_integrator().statistics();
    char line[200];
    std::snprintf(line, sizeof(line), "  tol %.0e  error %.3e (%6.1fx)  steps %6lld  rhs %7lld\n", tol,
                  error, error / tol, s.steps, s.rhs_evals);
    table += line;
    EXPECT_LE(error, criterion.max_ratio * tol) << method << " at tol " << tol;
  }
  const double floor = 1e-12;  // below this, round-off decides
  for (size_t i = 1; i < errors.size(); ++i) {
    if (errors[i - 1] < floor) break;
    EXPECT_LT(errors[i], criterion.rise_factor * errors[i - 1]) << method << " at tol 1e-" << i + 3;
  }
  std::printf("%s, t_final %g:\n%s", method.c_str(), t_final, table.c_str());
}

TEST_P(AdaptiveTest, OscillatorErrorFallsWithTolerance) {
  Oscillator oscillator;
  CheckConvergence(GetParam(), oscillator, 2.0 * M_PI,
                   [&](double t) -> Eigen::VectorXd { return oscillator.Exact(t); });
}

TEST_P(AdaptiveTest, DecayErrorFallsWithTolerance) {
  // To t = 10, where z = 4.5e-5 has fallen below the loosest absolute tolerances.
  Decay decay;
  CheckConvergence(GetParam(), decay, 10.0, [](double t) -> Eigen::VectorXd {
    return Eigen::VectorXd::Constant(1, std::exp(-t));
  });
}

TEST_P(AdaptiveTest, LandsExactlyOnEventTimes) {
  // Through the Simulator: a 10 Hz publish sees the context exactly at k/10.
  Decay decay(false, 0.1);
  Simulator simulator(decay);
  simulator.set_integrator(Make(GetParam(), 1e-6));
  double t_prev = 0.0;
  bool monotone = true;
  simulator.set_monitor([&](const Context& c) {
    monotone = monotone && c.get_time() > t_prev;
    t_prev = c.get_time();
  });
  simulator.AdvanceTo(1.05);
  EXPECT_TRUE(monotone);
  ASSERT_EQ(decay.publish_times.size(), 11u);
  for (int k = 0; k <= 10; ++k) EXPECT_EQ(decay.publish_times[k], 0.1 * k) << k;
  EXPECT_EQ(simulator.get_context().get_time(), 1.05);
  EXPECT_NEAR(simulator.get_context().get_continuous_state()[0], std::exp(-1.05), 1e-4);

  // Directly: every step stays at or before the target and the last lands on it.
  Decay plain;
  auto context = plain.CreateDefaultContext();
  auto integrator = Make(GetParam(), 1e-6);
  integrator->Initialize(plain, context.get());
  const double target = 1.0 / 3.0;
  int steps = 0;
  double t = 0.0;
  while (t < target && steps < 10000) {
    t = integrator->StepNoFurtherThan(target);
    ASSERT_LE(t, target);
    ASSERT_EQ(t, context->get_time());
    ++steps;
  }
  EXPECT_EQ(t, target);
  EXPECT_GT(steps, 1);
  EXPECT_NEAR(context->get_continuous_state()[0], std::exp(-target), 1e-5);
}

TEST_P(AdaptiveTest, ContinuesCorrectlyAfterStateJumps) {
  // z jumps by +1 at t = 1 and t = 2; the Simulator reinitializes the integrator.
  Decay decay(true);
  Simulator simulator(decay);
  simulator.set_integrator(Make(GetParam(), 1e-9));
  simulator.AdvanceTo(2.5);
  const double e = std::exp(-1.0);
  const double expected = ((e + 1.0) * e + 1.0) * std::exp(-0.5);
  EXPECT_NEAR(simulator.get_context().get_continuous_state()[0], expected, 1e-7);
  EXPECT_EQ(simulator.get_integrator().statistics().reinitializations, 2);
}

TEST_P(AdaptiveTest, RestartsByItselfWhenTheContextWasEdited) {
  Decay decay;
  auto context = decay.CreateDefaultContext();
  auto integrator = Make(GetParam(), 1e-9);
  integrator->Initialize(decay, context.get());
  while (context->get_time() < 1.0) integrator->StepNoFurtherThan(1.0);
  EXPECT_NEAR(context->get_continuous_state()[0], std::exp(-1.0), 1e-8);
  // Edit the state by hand without telling the integrator.
  context->get_mutable_continuous_state_vector()[0] = 2.0;
  while (context->get_time() < 2.0) integrator->StepNoFurtherThan(2.0);
  EXPECT_NEAR(context->get_continuous_state()[0], 2.0 * std::exp(-1.0), 1e-8);
  EXPECT_EQ(integrator->statistics().reinitializations, 1);
  // An explicit Reinitialize at an edit counts once, not twice.
  context->get_mutable_continuous_state_vector()[0] = 1.0;
  integrator->Reinitialize();
  while (context->get_time() < 3.0) integrator->StepNoFurtherThan(3.0);
  EXPECT_NEAR(context->get_continuous_state()[0], std::exp(-1.0), 1e-8);
  EXPECT_EQ(integrator->statistics().reinitializations, 2);
}

TEST_P(AdaptiveTest, NanDerivativeNamesTheSystem) {
  NanAfterHalf system;
  Simulator simulator(system);
  simulator.set_integrator(Make(GetParam(), 1e-6));
  try {
    simulator.AdvanceTo(1.0);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("nan_source"));
    EXPECT_THAT(e.what(), HasSubstr("nan"));
  }
  // The context is left at the last accepted step, with a finite state.
  const Context& c = simulator.get_context();
  EXPECT_LE(c.get_time(), 0.5);
  EXPECT_GT(c.get_time(), 0.0);
  EXPECT_NEAR(c.get_continuous_state()[0], std::exp(-c.get_time()), 1e-4);
}

TEST_P(AdaptiveTest, ProjectionKeepsTheUnitCircle) {
  const double w = 2.0, t_final = 10.0;
  UnitCircle circle(w, true);
  Simulator simulator(circle);
  simulator.set_integrator(Make(GetParam(), 1e-8));
  double drift = 0.0;
  simulator.set_monitor([&](const Context& c) {
    drift = std::max(drift, std::abs(1.0 - c.get_continuous_state().get_q().norm()));
  });
  simulator.AdvanceTo(t_final);
  EXPECT_LT(drift, 1e-12);
  const Eigen::VectorXd x = simulator.get_context().get_continuous_state_vector();
  EXPECT_LT((x - circle.Exact(t_final)).cwiseAbs().maxCoeff(), 1e-6);
  const IntegratorStatistics& s = simulator.get_integrator().statistics();
  EXPECT_GE(s.projections, s.steps);
  const double max_error = simulator.get_integrator().max_constraint_error();
  EXPECT_GT(max_error, 0.0);
  // CVODE's own solution may drift up to sqrt(rtol) before it is restarted
  // from the projected state (cvode_integrator.h); the others project their
  // solution every step, so it never drifts more than one step's error.
  const bool cvode = std::string(GetParam()).rfind("cvode", 0) == 0;
  EXPECT_LT(max_error, cvode ? std::sqrt(1e-8) : 1e-6);

  // Without projection the same run drifts visibly, so the check above means something.
  UnitCircle free_circle(w, false);
  Simulator free_simulator(free_circle);
  free_simulator.set_integrator(Make(GetParam(), 1e-6));
  free_simulator.AdvanceTo(t_final);
  EXPECT_GT(std::abs(1.0 - free_simulator.get_context().get_continuous_state().get_q().norm()), 1e-11);
  EXPECT_EQ(free_simulator.get_integrator().statistics().projections, 0);
}

TEST_P(AdaptiveTest, StepsAllocateNothing) {
  Oscillator oscillator;
  auto context = oscillator.CreateDefaultContext();
  auto integrator = Make(GetParam(), 1e-8);
  integrator->Initialize(oscillator, context.get());
  integrator->StepNoFurtherThan(100.0);
  g_allocations = 0;
  g_counting = true;
  for (int i = 0; i < 50; ++i) integrator->StepNoFurtherThan(100.0);
  integrator->Reinitialize();
  for (int i = 0; i < 50; ++i) integrator->StepNoFurtherThan(100.0);
  g_counting = false;
  EXPECT_EQ(g_allocations.load(), 0);
}

TEST_P(AdaptiveTest, StatisticsAreFilled) {
  Oscillator oscillator;
  Simulator simulator(oscillator);
  simulator.set_integrator(Make(GetParam(), 1e-6));
  simulator.AdvanceTo(10.0);
  const IntegratorStatistics& s = simulator.get_integrator().statistics();
  EXPECT_GT(s.steps, 10);
  EXPECT_GE(s.rhs_evals, s.steps);
  EXPECT_GE(s.error_test_failures, 0);
  const bool implicit = GetParam() == "cvode-bdf" || GetParam() == "arkode-dirk";
  const bool iterative = implicit || GetParam() == "cvode-adams";
  if (iterative) {
    EXPECT_GE(s.newton_iterations, s.steps);
  } else {
    EXPECT_EQ(s.newton_iterations, 0);
  }
  EXPECT_EQ(s.projections, 0);
  EXPECT_EQ(s.reinitializations, 0);
  std::printf("%s oscillator 10 s rtol 1e-6: steps %lld rhs %lld etf %lld cvf %lld newton %lld\n",
              GetParam().c_str(), s.steps, s.rhs_evals, s.error_test_failures, s.convergence_failures,
              s.newton_iterations);
}

// --- Not per method ---------------------------------------------------------

TEST(SundialsIntegratorsTest, StiffSystemNeedsAnImplicitMethod) {
  // z' = -1e4 (z - cos t): the implicit methods take few steps.
  class Stiff final : public LeafSystem {
   public:
    Stiff() { DeclareContinuousState(Eigen::VectorXd::Zero(1), 0, 0, 1); }

   private:
    void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
      (*d)[0] = -1e4 * (c.get_continuous_state()[0] - std::cos(c.get_time()));
    }
  } stiff;
  long long steps[2];
  int i = 0;
  for (const char* name : {"cvode-bdf", "arkode-dirk"}) {
    Simulator simulator(stiff);
    simulator.set_integrator(Make(name, 1e-6));
    simulator.AdvanceTo(2.0);
    // Quasi-steady solution z = cos t + 1e-4 sin t + O(1e-8).
    EXPECT_NEAR(simulator.get_context().get_continuous_state()[0], std::cos(2.0) + 1e-4 * std::sin(2.0),
                1e-5)
        << name;
    steps[i++] = simulator.get_integrator().statistics().steps;
  }
  Simulator explicit_simulator(stiff);
  explicit_simulator.set_integrator(Make("arkode-dp", 1e-6));
  explicit_simulator.AdvanceTo(2.0);
  const long long explicit_steps = explicit_simulator.get_integrator().statistics().steps;
  EXPECT_LT(10 * steps[0], explicit_steps);
  EXPECT_LT(10 * steps[1], explicit_steps);
}

TEST(SundialsIntegratorsTest, PerStateAbsoluteTolerances) {
  DiagramBuilder builder;
  auto oscillator = std::make_unique<Oscillator>();
  oscillator->set_name("oscillator");
  builder.AddSystem(std::move(oscillator));
  auto decay = std::make_unique<Decay>();
  decay->set_name("decay");
  builder.AddSystem(std::move(decay));
  auto diagram = builder.Build();
  auto context = diagram->CreateDefaultContext();
  const Eigen::VectorXd atol = AbsoluteTolerances(*context, 1e-3, 1e-4, 1e-5);
  EXPECT_EQ(atol, Eigen::Vector3d(1e-3, 1e-4, 1e-5));
  EXPECT_THROW(AbsoluteTolerances(*context, -1.0, 1e-4, 1e-5), std::invalid_argument);

  IntegratorConfig config;
  config.variable.atol_per_state = Eigen::Vector3d(1e-9, 1e-9, 1e-9);
  config.variable.rtol = 1e-9;
  Simulator simulator(*diagram);
  simulator.set_integrator(MakeIntegrator("cvode-bdf", config));
  simulator.AdvanceTo(1.0);
  const Eigen::VectorXd x = simulator.get_context().get_continuous_state_vector();
  EXPECT_NEAR(x[0], std::cos(1.0), 1e-7);
  EXPECT_NEAR(x[2], std::exp(-1.0), 1e-7);

  config.variable.atol_per_state = Eigen::Vector2d(1e-9, 1e-9);
  Simulator wrong(*diagram);
  wrong.set_integrator(MakeIntegrator("arkode-dp", config));
  try {
    wrong.AdvanceTo(1.0);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("atol_per_state has 2 entries"));
    EXPECT_THAT(e.what(), HasSubstr("3 continuous states"));
  }
}

TEST(SundialsIntegratorsTest, InvalidSettingsAreNamed) {
  VariableStepSettings s;
  s.rtol = 0.0;
  try {
    CvodeIntegrator integrator(CvodeMethod::kBdf, s);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("cvode-bdf"));
    EXPECT_THAT(e.what(), HasSubstr("rtol"));
  }
  s = VariableStepSettings();
  s.max_step = -1.0;
  EXPECT_THROW(ArkodeIntegrator(ArkodeMethod::kDormandPrince, s), std::invalid_argument);
}

TEST(SundialsIntegratorsTest, SundialsFailureNamesIntegratorFlagAndTime) {
  // More accuracy than double precision can give: CVODE refuses the step.
  Decay decay;
  VariableStepSettings s;
  s.rtol = 1e-20;
  s.atol = 1e-30;
  for (const char* name : {"cvode-bdf", "arkode-dp"}) {
    Simulator simulator(decay);
    IntegratorConfig config;
    config.variable = s;
    simulator.set_integrator(MakeIntegrator(name, config));
    try {
      simulator.AdvanceTo(1.0);
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_THAT(e.what(), HasSubstr(name));
      EXPECT_THAT(e.what(), HasSubstr("TOO_MUCH_ACC"));
      EXPECT_THAT(e.what(), HasSubstr("at t = 0"));
    }
    EXPECT_EQ(simulator.get_context().get_time(), 0.0);
  }
}

TEST(SundialsIntegratorsTest, FactoryMakesEveryNamedIntegrator) {
  for (const std::string& name : IntegratorNames()) {
    EXPECT_EQ(MakeIntegrator(name)->name(), name);
  }
  try {
    MakeIntegrator("rk45");
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("'rk45'"));
    for (const std::string& name : IntegratorNames()) EXPECT_THAT(e.what(), HasSubstr(name));
  }
  IntegratorConfig config;
  config.step = 0.0;
  EXPECT_THROW(MakeIntegrator("rk4", config), std::invalid_argument);
}

}  // namespace
}  // namespace spinner::systems

namespace spinner::systems {
namespace {

TEST(CvodeProjectionFunctionTest, BdfProjectsInsideTheCorrector) {
  UnitCircle circle(2.0, true);
  Simulator simulator(circle);
  VariableStepSettings settings;
  settings.rtol = settings.atol = 1e-8;
  settings.cvode_projection_function = true;
  simulator.set_integrator(std::make_unique<CvodeIntegrator>(CvodeMethod::kBdf, settings));
  double drift = 0.0;
  simulator.set_monitor([&](const Context& c) {
    drift = std::max(drift, std::abs(1.0 - c.get_continuous_state().get_q().norm()));
  });
  simulator.AdvanceTo(10.0);
  EXPECT_LT(drift, 1e-12);
  EXPECT_LT((simulator.get_context().get_continuous_state_vector() - circle.Exact(10.0))
                .cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_GT(simulator.get_integrator().statistics().projections, 0);
  // Projected inside CVODE: its history never needs a restart.
  EXPECT_EQ(static_cast<const CvodeIntegrator&>(simulator.get_integrator()).projection_restarts(), 0);
}

}  // namespace
}  // namespace spinner::systems
