// The RealtimeExecutor's loop allocates nothing once running: periodic
// discrete and unrestricted updates, publishes, vector ports between blocks,
// and message events notified from another thread. Counts heap allocations
// with a replaced global operator new, from the first periodic event to the
// safe-state callback.
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <new>
#include <thread>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/realtime/realtime_executor.h"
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

class Source final : public LeafSystem {
 public:
  Source() {
    DeclareDiscreteState(Eigen::VectorXd::Zero(3));
    DeclareVectorOutputPort("y", 3, &Source::CalcY, OutputDependence::kStateOnly);
    DeclarePeriodicUnrestrictedUpdateEvent(0.002, 0.0, [](const Context& c, State* s) {
      g_counting = true;  // from the first event on
      s->get_mutable_discrete_state(0) = c.get_discrete_state(0).array() + 1.0;
    });
  }

 private:
  void CalcY(const Context& c, Eigen::VectorXd* y) const { *y = c.get_discrete_state(0); }
};

class Filter final : public LeafSystem {
 public:
  Filter() {
    DeclareVectorInputPort("u", 3);
    DeclareDiscreteState(Eigen::VectorXd::Zero(3));
    DeclarePeriodicDiscreteUpdateEvent(0.002, 0.0, [this](const Context& c, DiscreteValues* d) {
      d->get_mutable_vector(0) = 0.5 * c.get_discrete_state(0) + 0.5 * get_input_port(0).Eval(c);
    });
    DeclarePeriodicPublishEvent(0.004, 0.001, [](const Context& c) {
      volatile double sink = c.get_discrete_state(0).sum();
      (void)sink;
    });
  }
};

TEST(RealtimeLimitMallocTest, TheLoopAllocatesNothing) {
  DiagramBuilder builder;
  auto* source = builder.AddSystem<Source>();
  auto* filter = builder.AddSystem<Filter>();
  builder.Connect(source->get_output_port(0), filter->get_input_port(0));
  auto diagram = builder.Build();
  RealtimeExecutorOptions o;
  o.run_until_stopped = true;
  o.try_realtime_priority = false;
  o.lock_memory = false;
  o.safe_state = [](const Context&, StopReason) { g_counting = false; };
  RealtimeExecutor ex(*diagram, o);
  const int id = ex.AddMessageUpdate(*filter, [](const Context& c, State* s) {
    s->get_mutable_discrete_state(0) = c.get_discrete_state(0) * 0.0;
  });
  std::thread pusher([&] {
    for (int i = 0; i < 50; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(3));
      ex.Notify(id);
    }
    ex.Stop();
  });
  ex.Run();
  pusher.join();
  EXPECT_FALSE(g_counting.load());
  EXPECT_GT(ex.Stats().event_times, 20);
  EXPECT_GT(ex.Stats().message_events, 10);
  EXPECT_EQ(g_allocations.load(), 0);
}

}  // namespace
}  // namespace spinner::systems
