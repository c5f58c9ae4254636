#include "spinner/systems/primitives/integrator_block.h"

#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/constant.h"

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(IntegratorBlockTest, DerivativeIsInputOutputIsState) {
  IntegratorBlock integrator(Eigen::Vector2d(1.0, -1.0));
  EXPECT_EQ(integrator.num_continuous_states(), 2);
  EXPECT_EQ(integrator.get_input_port(0).size(), 2);
  EXPECT_EQ(integrator.get_output_port(0).size(), 2);
  EXPECT_FALSE(integrator.HasDirectFeedthrough(0, 0));
  auto context = integrator.CreateDefaultContext();
  EXPECT_EQ(context->get_continuous_state().num_z(), 2);
  EXPECT_EQ(integrator.get_output_port(0).Eval(*context), Eigen::Vector2d(1.0, -1.0));
  integrator.get_input_port(0).FixValue(context.get(), Eigen::Vector2d(3.0, 4.0));
  Eigen::VectorXd xdot(2);
  ContinuousState d(xdot.data(), 0, 0, 2);
  integrator.CalcTimeDerivatives(*context, &d);
  EXPECT_EQ(xdot, Eigen::Vector2d(3.0, 4.0));
  integrator.set_initial_value(context.get(), Eigen::Vector2d(7.0, 8.0));
  EXPECT_EQ(integrator.get_output_port(0).Eval(*context), Eigen::Vector2d(7.0, 8.0));
}

TEST(IntegratorBlockTest, ConstantInputGivesTheExactRamp) {
  // x(t) = x0 + c t. RK4 is exact for polynomials of degree <= 4, so only
  // rounding remains.
  DiagramBuilder builder;
  auto* source = builder.AddNamedSystem<Constant>("rate", Eigen::Vector2d(2.0, -0.5));
  auto* integrator = builder.AddNamedSystem<IntegratorBlock>("x", 2);
  builder.Connect(*source, *integrator);
  builder.ExportOutput(integrator->get_output_port(0), "x");
  auto diagram = builder.Build();
  Simulator simulator(*diagram);
  Context& x_context =
      diagram->GetMutableSubsystemContext(*integrator, &simulator.get_mutable_context());
  integrator->set_initial_value(&x_context, Eigen::Vector2d(1.0, 3.0));
  simulator.ResetIntegrator<RungeKutta4Integrator>(0.01);
  simulator.AdvanceTo(1.2345);
  const double t = simulator.get_context().get_time();
  EXPECT_EQ(t, 1.2345);
  const Eigen::VectorXd& x = diagram->get_output_port(0).Eval(simulator.get_context());
  EXPECT_NEAR(x[0], 1.0 + 2.0 * t, 1e-13);
  EXPECT_NEAR(x[1], 3.0 - 0.5 * t, 1e-13);
}

TEST(IntegratorBlockTest, DoubleIntegratorGivesTheExactParabola) {
  // a -> v -> p: p(t) = p0 + v0 t + a t^2 / 2, exact under RK4.
  DiagramBuilder builder;
  auto* a = builder.AddNamedSystem<Constant>("a", Eigen::VectorXd::Constant(1, -9.81));
  auto* v = builder.AddNamedSystem<IntegratorBlock>("v", Eigen::VectorXd::Constant(1, 4.0));
  auto* p = builder.AddNamedSystem<IntegratorBlock>("p", Eigen::VectorXd::Constant(1, 10.0));
  builder.Connect(*a, *v);
  builder.Connect(*v, *p);
  auto diagram = builder.Build();
  Simulator simulator(*diagram);
  simulator.ResetIntegrator<RungeKutta4Integrator>(0.05);
  simulator.AdvanceTo(2.0);
  const Context& p_context = diagram->GetSubsystemContext(*p, simulator.get_context());
  const double t = 2.0;
  EXPECT_NEAR(p->get_output_port(0).Eval(p_context)[0], 10.0 + 4.0 * t - 0.5 * 9.81 * t * t, 1e-12);
}

TEST(IntegratorBlockTest, StandaloneWithFixedInput) {
  IntegratorBlock integrator(1);
  Simulator simulator(integrator);
  integrator.get_input_port(0).FixValue(&simulator.get_mutable_context(),
                                        Eigen::VectorXd::Constant(1, 0.25));
  simulator.AdvanceTo(4.0);
  EXPECT_NEAR(integrator.get_output_port(0).Eval(simulator.get_context())[0], 1.0, 1e-13);
}

TEST(IntegratorBlockTest, BadArgumentsNameTheProblem) {
  try {
    IntegratorBlock integrator(0);
    FAIL() << "size 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("IntegratorBlock: the size n must be >= 1, got 0"));
  }
  try {
    IntegratorBlock integrator(Eigen::Vector2d(0.0, std::numeric_limits<double>::infinity()));
    FAIL() << "an infinite initial value was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("IntegratorBlock: initial value[1] = inf is not finite"));
  }
  IntegratorBlock integrator(2);
  integrator.set_name("yaw");
  auto context = integrator.CreateDefaultContext();
  try {
    integrator.set_initial_value(context.get(), Eigen::Vector3d::Zero());
    FAIL() << "a wrong size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("system '::yaw'"));
    EXPECT_THAT(e.what(), HasSubstr("has 2 states, got a vector of size 3"));
  }
  IntegratorBlock other(2);
  other.set_name("pitch");
  auto other_context = other.CreateDefaultContext();
  try {
    integrator.set_initial_value(other_context.get(), Eigen::Vector2d::Zero());
    FAIL() << "another block's context was accepted";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("pitch"));
    EXPECT_THAT(e.what(), HasSubstr("yaw"));
  }
}

}  // namespace
}  // namespace spinner::systems
