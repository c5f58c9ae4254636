// Diagram behaviour: evaluation through connections and exports, context
// tree, nested diagrams, and unset exported inputs.
#include "spinner/diagrams/diagram.h"

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {
namespace {

// xdot = -a x + u, y = x.
class Lag final : public LeafSystem {
 public:
  explicit Lag(double a, double x0) : a_(a) {
    DeclareVectorInputPort("u", 1);
    DeclareContinuousState(Eigen::VectorXd::Constant(1, x0), 0, 0, 1);
    DeclareVectorOutputPort("y", 1, &Lag::CalcY, OutputDependence::kStateOnly);
  }

 private:
  void CalcY(const Context& c, Eigen::VectorXd* y) const { *y = c.get_continuous_state_vector(); }
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    (*d)[0] = -a_ * c.get_continuous_state()[0] + get_input_port(0).Eval(c)[0];
  }
  double a_;
};

// y = k u, and a discrete sampler of u at 0.1 s (discrete state).
class ScaleAndSample final : public LeafSystem {
 public:
  explicit ScaleAndSample(double k) : k_(k) {
    DeclareVectorInputPort("u", 1);
    DeclareDiscreteState(1);
    DeclareVectorOutputPort("y", 1, &ScaleAndSample::CalcY);
    DeclarePeriodicDiscreteUpdateEvent(0.1, 0.0, &ScaleAndSample::Sample);
  }

 private:
  void CalcY(const Context& c, Eigen::VectorXd* y) const {
    *y = k_ * get_input_port(0).Eval(c) + c.get_discrete_state(0);
  }
  void Sample(const Context& c, DiscreteValues* next) const {
    next->get_mutable_vector(0) = 0.01 * get_input_port(0).Eval(c);
  }
  double k_;
};

// Loop: lag1 -> scale -> lag2 -> (back to) lag1.
void AddLoop(DiagramBuilder* b, std::string prefix) {
  auto* l1 = b->AddNamedSystem<Lag>(prefix + "lag1", 1.0, 1.0);
  auto* s = b->AddNamedSystem<ScaleAndSample>(prefix + "scale", -2.0);
  auto* l2 = b->AddNamedSystem<Lag>(prefix + "lag2", 3.0, 0.5);
  b->Connect(l1->get_output_port(0), s->get_input_port(0));
  b->Connect(s->get_output_port(0), l2->get_input_port(0));
  b->Connect(l2->get_output_port(0), l1->get_input_port(0));
}

std::unique_ptr<Diagram> Flat() {
  DiagramBuilder b;
  AddLoop(&b, "");
  return b.Build();
}

// The same loop split across two levels: lag1 and scale inside "inner".
std::unique_ptr<Diagram> Nested() {
  DiagramBuilder ib;
  auto* l1 = ib.AddNamedSystem<Lag>("lag1", 1.0, 1.0);
  auto* s = ib.AddNamedSystem<ScaleAndSample>("scale", -2.0);
  ib.Connect(l1->get_output_port(0), s->get_input_port(0));
  ib.ExportInput(l1->get_input_port(0), "u");
  ib.ExportOutput(s->get_output_port(0), "y");
  auto inner = ib.Build();
  inner->set_name("inner");
  DiagramBuilder b;
  auto* in = b.AddSystem(std::move(inner));
  auto* l2 = b.AddNamedSystem<Lag>("lag2", 3.0, 0.5);
  b.Connect(in->get_output_port(0), l2->get_input_port(0));
  b.Connect(l2->get_output_port(0), in->get_input_port(0));
  b.ExportOutput(l2->get_output_port(0), "x2");
  return b.Build();
}

TEST(DiagramTest, ContextTreeAndStateLayout) {
  auto d = Nested();
  EXPECT_EQ(d->num_continuous_states(), 2);
  auto context = d->CreateDefaultContext();
  EXPECT_EQ(context->get_continuous_state_vector(), Eigen::Vector2d(1.0, 0.5));
  const System& inner = d->GetSubsystemByName("inner");
  const System& lag1 = static_cast<const Diagram&>(inner).GetSubsystemByName("lag1");
  EXPECT_EQ(lag1.GetPathName(), "::diagram::inner::lag1");
  Context& lag1_context = d->GetMutableSubsystemContext(lag1, context.get());
  // A leaf's state is a view of the root's vector.
  lag1_context.get_mutable_continuous_state_vector()[0] = 7.0;
  EXPECT_EQ(context->get_continuous_state_vector()[0], 7.0);
  EXPECT_EQ(d->GetOutputPort("x2").Eval(*context)[0], 0.5);
  EXPECT_THROW(d->GetSubsystemByName("nope"), std::logic_error);
}

TEST(DiagramTest, FeedthroughOfNestedDiagram) {
  DiagramBuilder ib;
  auto* s = ib.AddNamedSystem<ScaleAndSample>("scale", 1.0);
  auto* l = ib.AddNamedSystem<Lag>("lag", 1.0, 0.0);
  ib.ExportInput(s->get_input_port(0), "u1");
  ib.ExportInput(l->get_input_port(0), "u2");
  ib.ExportOutput(s->get_output_port(0), "y1");
  ib.ExportOutput(l->get_output_port(0), "y2");
  auto d = ib.Build();
  EXPECT_TRUE(d->HasDirectFeedthrough(0, 0));
  EXPECT_FALSE(d->HasDirectFeedthrough(0, 1));
  EXPECT_FALSE(d->HasDirectFeedthrough(1, 1));
  EXPECT_FALSE(d->HasDirectFeedthrough(1, 0));
}

TEST(DiagramTest, NestedSimulatesIdenticallyToFlat) {
  auto flat = Flat();
  auto nested = Nested();
  Simulator a(*flat), b(*nested);
  a.AdvanceTo(3.0);
  b.AdvanceTo(3.0);
  // Same arithmetic in the same order: bitwise equal.
  EXPECT_EQ(a.get_context().get_continuous_state_vector(),
            b.get_context().get_continuous_state_vector());
  EXPECT_EQ(a.get_statistics().discrete_updates, b.get_statistics().discrete_updates);
  EXPECT_EQ(a.get_statistics().discrete_updates, 30);
  EXPECT_NE(a.get_context().get_continuous_state_vector()[0], 1.0);
}

TEST(DiagramTest, UnsetExportedInputFailsWhenSimulationStarts) {
  DiagramBuilder b;
  auto* l = b.AddNamedSystem<Lag>("lag", 1.0, 0.0);
  b.ExportInput(l->get_input_port(0), "force");
  auto d = b.Build();
  Simulator sim(*d);
  try {
    sim.AdvanceTo(1.0);
    FAIL() << "expected an error";
  } catch (const std::logic_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("input port 'force' (vector[1]) of system '::diagram'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("has no value"), std::string::npos) << msg;
  }
  d->get_input_port(0).FixValue(&sim.get_mutable_context(), Eigen::VectorXd::Constant(1, 1.0));
  sim.AdvanceTo(1.0);
  EXPECT_NEAR(sim.get_context().get_continuous_state_vector()[0], 1.0 - std::exp(-1.0), 1e-10);
}

TEST(DiagramTest, FixingAConnectedSubsystemInputIsRefused) {
  auto d = Flat();
  auto context = d->CreateDefaultContext();
  const System& lag1 = d->GetSubsystemByName("lag1");
  Context& c = d->GetMutableSubsystemContext(lag1, context.get());
  EXPECT_THROW(lag1.get_input_port(0).FixValue(&c, Eigen::VectorXd::Zero(1)), std::logic_error);
}

}  // namespace
}  // namespace spinner::systems
