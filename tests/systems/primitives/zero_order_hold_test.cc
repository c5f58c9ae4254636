#include "spinner/systems/primitives/zero_order_hold.h"

#include <cmath>
#include <limits>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/adder.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/integrator_block.h"
#include "spinner/systems/primitives/pass_through.h"

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(ZeroOrderHoldTest, Ports) {
  ZeroOrderHold zoh(0.1, 3);
  EXPECT_EQ(zoh.period(), 0.1);
  EXPECT_EQ(zoh.offset(), 0.0);
  EXPECT_EQ(zoh.get_input_port(0).size(), 3);
  EXPECT_EQ(zoh.get_output_port(0).size(), 3);
  EXPECT_FALSE(zoh.HasDirectFeedthrough(0, 0));
  ASSERT_EQ(zoh.periodic_events().size(), 1u);
  EXPECT_EQ(zoh.periodic_events()[0].kind, EventKind::kDiscreteUpdate);
  auto context = zoh.CreateDefaultContext();
  zoh.get_input_port(0).FixValue(context.get(), Eigen::Vector3d(1.0, 2.0, 3.0));
  // Nothing sampled yet: the initial held value.
  EXPECT_EQ(zoh.get_output_port(0).Eval(*context), Eigen::Vector3d::Zero());
}

TEST(ZeroOrderHoldTest, HoldsARampAtTheSamplingInstants) {
  // rate -> ramp -> hold: u(t) = 1 + 2 t, sampled every 0.1 s from t = 0
  // (the ramp starts at 1 so that the held value differs from the hold's
  // initial zero from the first sample on).
  const double rate = 2.0;
  const double u0 = 1.0;
  const double period = 0.1;
  DiagramBuilder builder;
  auto* source = builder.AddNamedSystem<Constant>("rate", Eigen::VectorXd::Constant(1, rate));
  auto* ramp = builder.AddNamedSystem<IntegratorBlock>("ramp", Eigen::VectorXd::Constant(1, u0));
  auto* zoh = builder.AddNamedSystem<ZeroOrderHold>("zoh", period, 1);
  builder.Connect(*source, *ramp);
  builder.Connect(*ramp, *zoh);
  auto diagram = builder.Build();
  Simulator simulator(*diagram);
  const Context& zoh_context = diagram->GetSubsystemContext(*zoh, simulator.get_context());
  struct Sample {
    double t, held;
  };
  std::vector<Sample> samples;
  simulator.set_monitor([&](const Context&) {
    samples.push_back({zoh_context.get_time(), zoh->get_output_port(0).Eval(zoh_context)[0]});
  });
  simulator.AdvanceTo(1.0);
  ASSERT_GT(samples.size(), 100u);
  // For t in (k T, (k + 1) T] the output is u(k T) = u0 + rate k T.
  std::vector<double> first_in_interval(10, std::numeric_limits<double>::quiet_NaN());
  for (const Sample& s : samples) {
    const int k = static_cast<int>(std::ceil(s.t / period - 1e-9)) - 1;
    ASSERT_GE(k, 0);
    ASSERT_LT(k, 10);
    EXPECT_NEAR(s.held, u0 + rate * k * period, 1e-12) << "t = " << s.t;
    if (std::isnan(first_in_interval[static_cast<size_t>(k)])) {
      first_in_interval[static_cast<size_t>(k)] = s.held;
    }
    // Constant in between: bit for bit the value of the first step after t_k.
    EXPECT_EQ(s.held, first_in_interval[static_cast<size_t>(k)]) << "t = " << s.t;
  }
  // The sample at t = 1.0 is pending until AdvancePendingEvents.
  simulator.AdvancePendingEvents();
  EXPECT_NEAR(zoh->get_output_port(0).Eval(zoh_context)[0], u0 + rate * 1.0, 1e-12);
  EXPECT_EQ(simulator.get_statistics().discrete_updates, 11);
}

TEST(ZeroOrderHoldTest, OffsetAndInitialValue) {
  ZeroOrderHold zoh(0.1, 1, 0.05);
  Simulator simulator(zoh);
  zoh.get_input_port(0).FixValue(&simulator.get_mutable_context(),
                                 Eigen::VectorXd::Constant(1, 7.0));
  zoh.set_initial_value(&simulator.get_mutable_context(), Eigen::VectorXd::Constant(1, -1.0));
  simulator.AdvanceTo(0.05);
  EXPECT_EQ(zoh.get_output_port(0).Eval(simulator.get_context())[0], -1.0);
  simulator.AdvanceTo(0.06);
  EXPECT_EQ(zoh.get_output_port(0).Eval(simulator.get_context())[0], 7.0);
}

// Builds r -> (+) -> block -> back into (+).
std::unique_ptr<Diagram> BuildLoop(bool with_hold, const ZeroOrderHold** hold) {
  DiagramBuilder builder;
  auto* r = builder.AddNamedSystem<Constant>("r", Eigen::VectorXd::Constant(1, 0.5));
  auto* sum = builder.AddNamedSystem<Adder>("sum", 2, 1);
  builder.Connect(r->get_output_port(0), sum->get_input_port(0));
  if (with_hold) {
    auto* zoh = builder.AddNamedSystem<ZeroOrderHold>("zoh", 0.1, 1);
    builder.Connect(sum->get_output_port(0), zoh->get_input_port(0));
    builder.Connect(zoh->get_output_port(0), sum->get_input_port(1));
    *hold = zoh;
  } else {
    auto* pass = builder.AddNamedSystem<PassThrough>("pass", 1);
    builder.Connect(sum->get_output_port(0), pass->get_input_port(0));
    builder.Connect(pass->get_output_port(0), sum->get_input_port(1));
  }
  return builder.Build();
}

TEST(ZeroOrderHoldTest, BreaksAnAlgebraicLoopWherePassThroughDoesNot) {
  const ZeroOrderHold* zoh = nullptr;
  try {
    BuildLoop(false, &zoh);
    FAIL() << "a PassThrough loop was built";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("algebraic loop"));
    EXPECT_THAT(e.what(), HasSubstr("pass"));
  }
  auto diagram = BuildLoop(true, &zoh);
  ASSERT_NE(zoh, nullptr);
  // A discrete accumulator: x_{k+1} = 0.5 + x_k, x_0 = 0, sampled at 0, 0.1, 0.2, 0.3.
  Simulator simulator(*diagram);
  simulator.AdvanceTo(0.35);
  const Context& c = diagram->GetSubsystemContext(*zoh, simulator.get_context());
  EXPECT_DOUBLE_EQ(zoh->get_output_port(0).Eval(c)[0], 4 * 0.5);
}

TEST(ZeroOrderHoldTest, BadArgumentsNameTheProblem) {
  for (double period : {0.0, -0.1, std::numeric_limits<double>::infinity()}) {
    try {
      ZeroOrderHold zoh(period, 1);
      FAIL() << "period " << period << " was accepted";
    } catch (const std::invalid_argument& e) {
      EXPECT_THAT(e.what(), HasSubstr("ZeroOrderHold: the period must be positive and finite"));
    }
  }
  try {
    ZeroOrderHold zoh(-0.1, 1);
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("got -0.1 s"));
  }
  try {
    ZeroOrderHold zoh(0.1, 1, -1.0);
    FAIL() << "a negative offset was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("ZeroOrderHold: the offset must be >= 0 and finite, got -1 s"));
  }
  try {
    ZeroOrderHold zoh(0.1, 0);
    FAIL() << "size 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("ZeroOrderHold: the size must be >= 1, got 0"));
  }
}

}  // namespace
}  // namespace spinner::systems
