// The primitives' Calc methods, and a simulation of them with a reserved log,
// allocate nothing. malloc itself is interposed (tests/test_utilities/allocation_counter.h:
// Eigen allocates with malloc, not operator new) and counts calls while a CountAllocations
// scope is open.

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/adder.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/constant_value.h"
#include "spinner/systems/primitives/demux.h"
#include "spinner/systems/primitives/gain.h"
#include "spinner/systems/primitives/integrator_block.h"
#include "spinner/systems/primitives/mux.h"
#include "spinner/systems/primitives/pass_through.h"
#include "spinner/systems/primitives/saturation.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/primitives/zero_order_hold.h"
#include "tests/test_utilities/allocation_counter.h"

namespace spinner::systems {
namespace {

using ::spinner::testing::CountAllocations;

TEST(AllocationTest, TheCounterSeesEigenAndNew) {
  CountAllocations counter;
  Eigen::VectorXd v(10);
  auto p = std::make_unique<int>(1);
  EXPECT_GE(counter.count(), 2);
}

// Evaluates every output port once (allocating the caches' contents), then
// again at a new time (the cache is invalid) while counting.
void ExpectCalcAllocatesNothing(const System& system, Context* context) {
  for (int i = 0; i < system.num_output_ports(); ++i)
    system.get_output_port(i).EvalAbstract(*context);
  context->SetTime(context->get_time() + 1.0);
  long count = 0;
  {
    CountAllocations counter;
    for (int i = 0; i < system.num_output_ports(); ++i)
      system.get_output_port(i).EvalAbstract(*context);
    count = counter.count();
  }
  EXPECT_EQ(count, 0) << "the outputs of '" << system.GetPathName() << "' allocated";
}

void FixAllInputs(const System& system, Context* context) {
  for (int i = 0; i < system.num_input_ports(); ++i) {
    const InputPort& port = system.get_input_port(i);
    port.FixValue(context, Eigen::VectorXd::LinSpaced(port.size(), -1.0, 2.0));
  }
}

TEST(AllocationTest, CalcMethodsAllocateNothing) {
  Eigen::MatrixXd D = Eigen::MatrixXd::Random(4, 6);
  std::vector<std::unique_ptr<LeafSystem>> systems;
  systems.push_back(std::make_unique<Constant>(Eigen::Vector3d(1.0, 2.0, 3.0)));
  systems.push_back(
      std::make_unique<ConstantValue<std::string>>("a string longer than SSO buffers"));
  systems.push_back(std::make_unique<Gain>(D));
  systems.push_back(std::make_unique<Gain>(3.0, 5));
  systems.push_back(std::make_unique<Adder>(std::vector<double>{1.0, -1.0, 1.0}, 4));
  systems.push_back(std::make_unique<IntegratorBlock>(3));
  systems.push_back(std::make_unique<PassThrough>(7));
  systems.push_back(std::make_unique<ZeroOrderHold>(0.1, 3));
  systems.push_back(std::make_unique<Saturation>(-0.5, 0.5, 6));
  systems.push_back(std::make_unique<Mux>(std::vector<int>{2, 3, 1}));
  systems.push_back(std::make_unique<Demux>(std::vector<int>{2, 3, 1}));
  for (const auto& system : systems) {
    auto context = system->CreateDefaultContext();
    FixAllInputs(*system, context.get());
    ExpectCalcAllocatesNothing(*system, context.get());
  }
  // The integrator's derivatives too.
  IntegratorBlock integrator(3);
  auto context = integrator.CreateDefaultContext();
  FixAllInputs(integrator, context.get());
  Eigen::VectorXd xdot(3);
  ContinuousState d(xdot.data(), 0, 0, 3);
  integrator.CalcTimeDerivatives(*context, &d);
  {
    CountAllocations counter;
    context->SetTime(2.0);
    integrator.CalcTimeDerivatives(*context, &d);
    EXPECT_EQ(counter.count(), 0);
  }
}

TEST(AllocationTest, SimulatingWithReservedLogsAllocatesNothing) {
  // rate -> ramp -> zoh -> gain -> saturation -> two logs (per step, periodic).
  DiagramBuilder builder;
  auto* rate = builder.AddNamedSystem<Constant>("rate", Eigen::Vector2d(1.0, -1.0));
  auto* ramp = builder.AddNamedSystem<IntegratorBlock>("ramp", 2);
  auto* zoh = builder.AddNamedSystem<ZeroOrderHold>("zoh", 0.01, 2);
  auto* gain = builder.AddNamedSystem<Gain>("gain", 2.0, 2);
  auto* saturation = builder.AddNamedSystem<Saturation>("saturation", -1.0, 1.0, 2);
  VectorLogOptions per_step;
  per_step.reserve = 1001;
  auto* step_log = builder.AddNamedSystem<VectorLog>("step_log", 2, per_step);
  VectorLogOptions periodic;
  periodic.period = 0.005;
  periodic.reserve = 200;
  auto* periodic_log = builder.AddNamedSystem<VectorLog>("periodic_log", 2, periodic);
  builder.Connect(*rate, *ramp);
  builder.Connect(*ramp, *zoh);
  builder.Connect(*zoh, *gain);
  builder.Connect(*gain, *saturation);
  builder.Connect(saturation->get_output_port(0), step_log->get_input_port(0));
  builder.Connect(saturation->get_output_port(0), periodic_log->get_input_port(0));
  auto diagram = builder.Build();
  Simulator simulator(*diagram);
  simulator.Initialize();
  long count = 0;
  {
    CountAllocations counter;
    simulator.AdvanceTo(1.0);
    count = counter.count();
  }
  EXPECT_EQ(count, 0);
  const Context& root = simulator.get_context();
  EXPECT_EQ(step_log->GetLog(diagram->GetSubsystemContext(*step_log, root)).num_samples(), 1001);
  EXPECT_EQ(periodic_log->GetLog(diagram->GetSubsystemContext(*periodic_log, root)).num_samples(),
            200);
}

TEST(AllocationTest, AnUnreservedLogDoesAllocate) {
  // The negative control: the counter sees the record growing in a run.
  DiagramBuilder builder;
  auto* rate = builder.AddNamedSystem<Constant>("rate", Eigen::Vector2d(1.0, -1.0));
  auto* log = builder.AddNamedSystem<VectorLog>("log", 2);
  builder.Connect(*rate, *log);
  auto diagram = builder.Build();
  Simulator simulator(*diagram);
  simulator.Initialize();
  long count = 0;
  {
    CountAllocations counter;
    simulator.AdvanceTo(1.0);
    count = counter.count();
  }
  EXPECT_GT(count, 0);
  EXPECT_EQ(log->GetLog(diagram->GetSubsystemContext(*log, simulator.get_context())).num_samples(),
            1001);
}

}  // namespace
}  // namespace spinner::systems
