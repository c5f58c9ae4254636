// Witness functions (zero crossings) and the selective restart policy.
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/explicit_euler_integrator.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {
namespace {

constexpr double kG = 9.81;

// A ball dropped from h0 that bounces with restitution e: q = h, v = hdot.
class BouncingBall final : public LeafSystem {
 public:
  BouncingBall(double h0, double e) : e_(e) {
    set_name("ball");
    DeclareContinuousState(Eigen::Vector2d(h0, 0.0), 1, 1, 0);
    impacts_ = DeclareScratch(std::vector<double>());
    DeclareWitnessFunction("ground", WitnessDirection::kFalling, &BouncingBall::Height,
                           &BouncingBall::Bounce);
  }
  const std::vector<double>& impacts(const Context& c) const {
    return c.get_mutable_scratch<std::vector<double>>(impacts_);
  }

 private:
  double Height(const Context& c) const { return c.get_continuous_state()[0]; }
  void Bounce(const Context& c, State* next) const {
    c.get_mutable_scratch<std::vector<double>>(impacts_).push_back(c.get_time());
    ContinuousState& x = next->get_mutable_continuous_state();
    x[0] = 0.0;
    x[1] = -e_ * x[1];
  }
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    (*d)[0] = c.get_continuous_state()[1];
    (*d)[1] = -kG;
  }
  double e_;
  int impacts_;
};

std::vector<double> ClosedFormImpacts(double h0, double e, int n) {
  std::vector<double> t;
  const double t1 = std::sqrt(2.0 * h0 / kG);
  double v = kG * t1, time = t1;
  for (int k = 0; k < n; ++k) {
    t.push_back(time);
    v *= e;
    time += 2.0 * v / kG;
  }
  return t;
}

void ExpectImpactsMatch(const std::string& integrator_name, double step_or_tol, double tol_s) {
  BouncingBall ball(1.0, 0.8);
  Simulator sim(ball);
  IntegratorConfig config;
  config.step = step_or_tol;
  config.variable.rtol = step_or_tol;
  config.variable.atol = step_or_tol;
  sim.set_integrator(MakeIntegrator(integrator_name, config));
  sim.AdvanceTo(3.0);
  const auto& got = ball.impacts(sim.get_context());
  const auto want = ClosedFormImpacts(1.0, 0.8, static_cast<int>(got.size()));
  ASSERT_GE(got.size(), 5u) << integrator_name;
  ASSERT_EQ(sim.get_statistics().witness_events, static_cast<long long>(got.size()));
  for (size_t k = 0; k < got.size(); ++k) {
    EXPECT_NEAR(got[k], want[k], tol_s) << integrator_name << " impact " << k;
  }
  // The next impact (after 3 s) has not happened yet.
  EXPECT_GT(ClosedFormImpacts(1.0, 0.8, static_cast<int>(got.size()) + 1).back(), 3.0);
}

TEST(WitnessTest, BouncingBallImpactTimesRk4) {
  // RK4 and the cubic Hermite interpolant are exact on a parabola.
  ExpectImpactsMatch("rk4", 0.01, 1e-12);
}

// CVODE and ARKODE locate the crossings with their own root finding: the
// criterion is the closed-form impact times to 1e-8 s.
class SundialsWitnessTest : public ::testing::TestWithParam<const char*> {};

TEST_P(SundialsWitnessTest, BouncingBallImpactTimes) { ExpectImpactsMatch(GetParam(), 1e-10, 1e-8); }

INSTANTIATE_TEST_SUITE_P(Sundials, SundialsWitnessTest,
                         ::testing::Values("cvode-bdf", "cvode-adams", "arkode-erk", "arkode-dp",
                                           "arkode-verner", "arkode-dirk"),
                         [](const auto& param_info) {
                           std::string name = param_info.param;
                           for (char& ch : name) ch = (ch == '-') ? '_' : ch;
                           return name;
                         });

TEST(WitnessTest, BouncingBallImpactTimesEuler) {
  // Euler is first order: the located crossing is only as good as the path.
  BouncingBall ball(1.0, 0.8);
  Simulator sim(ball);
  sim.ResetIntegrator<ExplicitEulerIntegrator>(1e-4);
  sim.AdvanceTo(1.0);
  ASSERT_FALSE(ball.impacts(sim.get_context()).empty());
  EXPECT_NEAR(ball.impacts(sim.get_context())[0], std::sqrt(2.0 / kG), 1e-3);
}

// zdot = -z + u; a counter that nobody reads; and a ZOH-like sampler feeding the plant.
class Lag final : public LeafSystem {
 public:
  Lag() {
    DeclareVectorInputPort("u", 1);
    DeclareContinuousState(Eigen::VectorXd::Constant(1, 1.0), 0, 0, 1);
    DeclareVectorOutputPort("y", 1, [](const Context& c, Eigen::VectorXd* y) {
      *y = c.get_continuous_state_vector();
    }, OutputDependence::kStateOnly);
  }
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    (*d)[0] = -c.get_continuous_state()[0] + get_input_port(0).Eval(c)[0];
  }
};

class Sampler final : public LeafSystem {
 public:
  explicit Sampler(bool constant_output) {
    DeclareVectorInputPort("u", 1);
    DeclareDiscreteState(1);
    DeclareVectorOutputPort("y", 1, [](const Context& c, Eigen::VectorXd* y) {
      *y = c.get_discrete_state(0);
    }, OutputDependence::kStateOnly);
    DeclarePeriodicDiscreteUpdateEvent(0.005, 0.0, [this, constant_output](const Context& c,
                                                                             DiscreteValues* next) {
      next->get_mutable_vector(0)[0] = constant_output ? 0.25 : -0.5 * get_input_port(0).Eval(c)[0];
    });
  }
};

struct Counts {
  long long restarts, avoided, reinit;
};

enum class Mode { kSamplerFeedsPlant, kSamplerOnlyWatches, kSamplerHoldsConstant };

// 200 Hz samplers read a first-order plant: 200 event times in [0, 1).
Counts RunSamplers(Mode mode) {
  DiagramBuilder b;
  auto* lag = b.AddNamedSystem<Lag>("lag");
  auto* sampler = b.AddNamedSystem<Sampler>("sampler", mode == Mode::kSamplerHoldsConstant);
  b.Connect(lag->get_output_port(0), sampler->get_input_port(0));
  if (mode == Mode::kSamplerOnlyWatches) {
    b.ExportInput(lag->get_input_port(0), "u");
    b.ExportOutput(sampler->get_output_port(0), "sample");
  } else {
    b.Connect(sampler->get_output_port(0), lag->get_input_port(0));
  }
  auto d = b.Build();
  Simulator sim(*d);
  if (mode == Mode::kSamplerOnlyWatches) {
    d->get_input_port(0).FixValue(&sim.get_mutable_context(), Eigen::VectorXd::Zero(1));
  }
  sim.AdvanceTo(1.0);
  EXPECT_EQ(sim.get_statistics().discrete_updates, 200);
  return {sim.get_statistics().integrator_restarts, sim.get_statistics().restarts_avoided,
          sim.get_integrator().statistics().reinitializations};
}

TEST(RestartPolicyTest, RestartsOnlyWhenTheDerivativesCanChange) {
  const Counts feeding = RunSamplers(Mode::kSamplerFeedsPlant);
  EXPECT_EQ(feeding.restarts, 200);
  EXPECT_EQ(feeding.avoided, 0);
  EXPECT_EQ(feeding.reinit, 200);
  // The sampler's state cannot reach the plant's derivative: never restart.
  const Counts watching = RunSamplers(Mode::kSamplerOnlyWatches);
  EXPECT_EQ(watching.restarts, 0);
  EXPECT_EQ(watching.avoided, 200);
  EXPECT_EQ(watching.reinit, 0);
  // It feeds the plant but its value changes only once (0 -> 0.25 at t = 0).
  const Counts constant = RunSamplers(Mode::kSamplerHoldsConstant);
  EXPECT_EQ(constant.restarts, 1);
  EXPECT_EQ(constant.avoided, 199);
}

}  // namespace
}  // namespace spinner::systems
