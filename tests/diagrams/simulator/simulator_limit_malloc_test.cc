// AdvanceTo allocates nothing in steady state, for a diagram of vector-port
// blocks with continuous and discrete state and periodic events. Counts heap
// allocations with a replaced global operator new.
#include <atomic>
#include <cstdlib>
#include <new>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/explicit_euler_integrator.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/framework/leaf_system.h"

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
}  // namespace

void* operator new(std::size_t size) {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
void operator delete(void* p) noexcept { std::free(p); }
void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace spinner::systems {
namespace {

// A 3-state plant xdot = A x + B u, output x.
class Plant final : public LeafSystem {
 public:
  Plant() {
    DeclareVectorInputPort("u", 1);
    DeclareContinuousState(Eigen::Vector3d(1.0, 0.0, -0.5), 1, 1, 1);
    DeclareVectorOutputPort("x", 3, &Plant::CalcX, OutputDependence::kStateOnly);
    A_ = Eigen::Matrix3d::Identity() * -0.3;
    A_(0, 1) = 1.0;
    B_ = Eigen::Vector3d(0.0, 1.0, 0.5);
  }

 private:
  void CalcX(const Context& c, Eigen::VectorXd* x) const { *x = c.get_continuous_state_vector(); }
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    d->get_mutable_vector().noalias() = A_ * c.get_continuous_state_vector();
    d->get_mutable_vector() += B_ * get_input_port(0).Eval(c)[0];
  }
  Eigen::MatrixXd A_;
  Eigen::VectorXd B_;
};

// A sampled state-feedback controller: discrete state holds u, updated at 100 Hz.
class Controller final : public LeafSystem {
 public:
  Controller() {
    DeclareVectorInputPort("x", 3);
    DeclareDiscreteState(1);
    DeclareVectorOutputPort("u", 1, &Controller::CalcU, OutputDependence::kStateOnly);
    DeclarePeriodicDiscreteUpdateEvent(0.01, 0.0, &Controller::Update);
    DeclarePeriodicPublishEvent(0.05, 0.0, &Controller::Publish);
    K_ = Eigen::RowVector3d(-1.0, -2.0, -0.5);
  }
  mutable double last_published = 0.0;

 private:
  void CalcU(const Context& c, Eigen::VectorXd* u) const { *u = c.get_discrete_state(0); }
  void Update(const Context& c, DiscreteValues* next) const {
    next->get_mutable_vector(0).noalias() = K_ * get_input_port(0).Eval(c);
  }
  void Publish(const Context& c) const { last_published = c.get_discrete_state(0)[0]; }
  Eigen::MatrixXd K_;
};

// y = k u with direct feedthrough, to put a chain of pulls in the loop.
class Scale final : public LeafSystem {
 public:
  explicit Scale(double k) : k_(k) {
    DeclareVectorInputPort("u", 3);
    DeclareVectorOutputPort("y", 3, &Scale::CalcY);
  }

 private:
  void CalcY(const Context& c, Eigen::VectorXd* y) const { *y = k_ * get_input_port(0).Eval(c); }
  double k_;
};

template <class I>
long AllocationsInSteadyState() {
  DiagramBuilder b;
  auto* plant = b.AddNamedSystem<Plant>("plant");
  auto* s1 = b.AddNamedSystem<Scale>("s1", 2.0);
  auto* s2 = b.AddNamedSystem<Scale>("s2", 0.5);
  auto* ctrl = b.AddNamedSystem<Controller>("controller");
  b.Connect(plant->get_output_port(0), s1->get_input_port(0));
  b.Connect(s1->get_output_port(0), s2->get_input_port(0));
  b.Connect(s2->get_output_port(0), ctrl->get_input_port(0));
  b.Connect(ctrl->get_output_port(0), plant->get_input_port(0));
  auto diagram = b.Build();
  Simulator sim(*diagram);
  sim.ResetIntegrator<I>(1e-3);
  sim.AdvanceTo(0.5);  // warm up
  g_allocations = 0;
  g_counting = true;
  sim.AdvanceTo(2.0);
  g_counting = false;
  EXPECT_GT(sim.get_statistics().discrete_updates, 150);
  EXPECT_NE(ctrl->last_published, 0.0);
  return g_allocations.load();
}

TEST(SimulatorLimitMallocTest, AdvanceToAllocatesNothingRk4) {
  EXPECT_EQ(AllocationsInSteadyState<RungeKutta4Integrator>(), 0);
}

TEST(SimulatorLimitMallocTest, AdvanceToAllocatesNothingEuler) {
  EXPECT_EQ(AllocationsInSteadyState<ExplicitEulerIntegrator>(), 0);
}

TEST(SimulatorLimitMallocTest, TheCounterCounts) {
  g_allocations = 0;
  g_counting = true;
  auto* p = new int(3);
  g_counting = false;
  delete p;
  EXPECT_EQ(g_allocations.load(), 1);
}

}  // namespace
}  // namespace spinner::systems
