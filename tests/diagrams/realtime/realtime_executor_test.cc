// RealtimeExecutor: refusal of continuous state, periodic
// timing against the wall clock, event ordering, message events, stopping on
// exceptions and signals, and statistics. Timing bounds are generous on
// purpose: a loaded CI machine must not flake these; counts and ordering are
// checked exactly.
#include "spinner/diagrams/realtime/realtime_executor.h"

#include <signal.h>
#include <time.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <memory>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {
namespace {

double MonotonicSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

class Integrator1 final : public LeafSystem {
 public:
  Integrator1() { DeclareContinuousState(1, 0, 0); }

 private:
  void DoCalcTimeDerivatives(const Context&, ContinuousState* d) const override {
    d->get_mutable_vector().setConstant(1.0);
  }
};

// Counts its updates and records the context time of each; publishes log
// ("U" for update, "P" for publish) into a shared trace.
class Counter final : public LeafSystem {
 public:
  Counter(double period, std::vector<double>* times, std::vector<std::string>* trace,
          bool publish = false)
      : times_(times), trace_(trace) {
    DeclareDiscreteState(Eigen::VectorXd::Zero(1));
    DeclarePeriodicDiscreteUpdateEvent(period, 0.0, [this](const Context& c, DiscreteValues* d) {
      d->get_mutable_vector(0)[0] = c.get_discrete_state(0)[0] + 1.0;
      if (times_) times_->push_back(c.get_time());
      if (trace_) trace_->push_back("U" + std::to_string(static_cast<int>(c.get_discrete_state(0)[0])));
    });
    if (publish) {
      DeclarePeriodicPublishEvent(period, 0.0, [this](const Context& c) {
        // Publishes see the updated state.
        if (trace_) trace_->push_back("P" + std::to_string(static_cast<int>(c.get_discrete_state(0)[0])));
      });
    }
  }

 private:
  std::vector<double>* times_;
  std::vector<std::string>* trace_;
};

RealtimeExecutorOptions Quiet(double duration) {
  RealtimeExecutorOptions o;
  o.duration = duration;
  o.try_realtime_priority = false;  // keep CI runs ordinary processes
  o.lock_memory = false;
  return o;
}

// Counts its 200 Hz updates and raises SIGINT at the updates numbered in `at` (1 = the first).
class SigintRaiser final : public LeafSystem {
 public:
  explicit SigintRaiser(std::vector<double> at) {
    DeclareDiscreteState(Eigen::VectorXd::Zero(1));
    DeclarePeriodicDiscreteUpdateEvent(0.005, 0.0, [at](const Context& c, DiscreteValues* d) {
      const double k = c.get_discrete_state(0)[0] + 1;
      d->get_mutable_vector(0)[0] = k;
      if (std::find(at.begin(), at.end(), k) != at.end()) raise(SIGINT);
    });
  }
};

// Run() throws std::runtime_error with exactly `what`.
void ExpectRunThrows(RealtimeExecutor* ex, const char* what) {
  try {
    ex->Run();
    ADD_FAILURE() << "Run() returned; expected std::runtime_error \"" << what << "\"";
  } catch (const std::runtime_error& e) {
    EXPECT_STREQ(e.what(), what);
  }
}

TEST(RealtimeExecutorTest, RefusesContinuousStateNamingTheLeaf) {
  DiagramBuilder builder;
  auto plant = std::make_unique<Integrator1>();
  plant->set_name("plant");
  builder.AddSystem(std::move(plant));
  builder.AddSystem<Counter>(0.01, nullptr, nullptr);
  auto diagram = builder.Build();
  try {
    RealtimeExecutor ex(*diagram, Quiet(0.1));
    FAIL() << "expected std::invalid_argument";
  } catch (const std::invalid_argument& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("plant"), std::string::npos) << what;
    EXPECT_NE(what.find("continuous state"), std::string::npos) << what;
  }
}

TEST(RealtimeExecutorTest, DiscreteCounterAt200HzRunsOnTheNominalGrid) {
  std::vector<double> times;
  times.reserve(1000);
  DiagramBuilder builder;
  const double period = 1.0 / 200;
  builder.AddSystem<Counter>(period, &times, nullptr);
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(0.5);
  o.miss_policy = MissPolicy::kRunAll;  // every occurrence runs, even on a loaded machine
  RealtimeExecutor ex(*diagram, o);
  const double w0 = MonotonicSeconds();
  EXPECT_EQ(ex.Run(), StopReason::kDuration);
  const double wall = MonotonicSeconds() - w0;
  // Events in [0, 0.5): exactly 100, at exactly t_k = k * period.
  ASSERT_EQ(times.size(), 100u);
  for (size_t k = 0; k < times.size(); ++k) {
    EXPECT_EQ(times[k], static_cast<double>(k) * period) << "k = " << k;
  }
  EXPECT_EQ(diagram->GetSubsystemContext(diagram->get_subsystem(0), ex.get_context()).get_discrete_state(0)[0],
            100.0);
  EXPECT_EQ(ex.Stats().discrete_updates, 100);
  EXPECT_EQ(ex.Stats().event_times, 100);
  // Real time: it took about the duration (generous bounds).
  EXPECT_GE(wall, 0.49);
  EXPECT_LT(wall, 2.0);
}

TEST(RealtimeExecutorTest, SkipPolicyStaysOnTheGrid) {
  std::vector<double> times;
  times.reserve(1000);
  DiagramBuilder builder;
  const double period = 1.0 / 200;
  builder.AddSystem<Counter>(period, &times, nullptr);
  auto diagram = builder.Build();
  RealtimeExecutor ex(*diagram, Quiet(0.5));
  ex.Run();
  // About 100 (fewer only if the machine was too loaded to keep up).
  EXPECT_GE(times.size(), 50u);
  EXPECT_LE(times.size(), 100u);
  EXPECT_EQ(static_cast<long long>(times.size()) + ex.Stats().skipped_events, 100);
  for (size_t i = 0; i < times.size(); ++i) {
    const double k = times[i] / period;
    EXPECT_EQ(times[i], std::round(k) * period);
    if (i > 0) {
      EXPECT_GT(times[i], times[i - 1]);
    }
  }
}

TEST(RealtimeExecutorTest, UpdatesRunBeforePublishesAtTheSameTime) {
  std::vector<std::string> trace;
  trace.reserve(100);
  DiagramBuilder builder;
  builder.AddSystem<Counter>(0.01, nullptr, &trace, /*publish=*/true);
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(0.05);
  o.miss_policy = MissPolicy::kRunAll;  // the order is the point, not the timing: a loaded machine skips nothing
  RealtimeExecutor ex(*diagram, o);
  ex.Run();
  const std::vector<std::string> expected = {"U0", "P1", "U1", "P2", "U2", "P3", "U3", "P4", "U4", "P5"};
  EXPECT_EQ(trace, expected);
  EXPECT_EQ(ex.Stats().publishes, 5);
}

TEST(RealtimeExecutorTest, NotifyRunsTheMessageHandlerPromptly) {
  DiagramBuilder builder;
  builder.AddSystem<Counter>(0.1, nullptr, nullptr);  // a slow periodic event
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(0.0);
  o.run_until_stopped = true;
  RealtimeExecutor ex(*diagram, o);
  std::atomic<double> handled_at{0.0};
  std::atomic<int> calls{0};
  const int id = ex.AddMessageHandler([&](Context&) {
    handled_at = MonotonicSeconds();
    ++calls;
  });
  // A message update of the leaf: commits like an unrestricted update.
  const auto& counter = dynamic_cast<const LeafSystem&>(diagram->get_subsystem(0));
  const int id2 = ex.AddMessageUpdate(counter, [](const Context& c, State* s) {
    s->get_mutable_discrete_state(0)[0] = c.get_discrete_state(0)[0] + 1000.0;
  });
  double notified_at = 0.0;
  std::thread pusher([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(130));  // between two periodic events
    notified_at = MonotonicSeconds();
    ex.Notify(id);
    ex.Notify(id2);
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    ex.Stop();
  });
  EXPECT_EQ(ex.Run(), StopReason::kStopRequested);
  pusher.join();
  EXPECT_EQ(calls.load(), 1);
  EXPECT_LT(handled_at.load() - notified_at, 0.050);
  EXPECT_EQ(ex.Stats().message_events, 2);
  EXPECT_EQ(ex.Stats().message_latency.count, 2);
  EXPECT_GE(diagram->GetSubsystemContext(counter, ex.get_context()).get_discrete_state(0)[0], 1000.0);
}

TEST(RealtimeExecutorTest, ExceptionInHandlerCallsSafeStateAndPropagates) {
  class Thrower final : public LeafSystem {
   public:
    Thrower() {
      DeclareDiscreteState(Eigen::VectorXd::Zero(1));
      DeclarePeriodicDiscreteUpdateEvent(0.005, 0.0, [](const Context& c, DiscreteValues* d) {
        if (c.get_discrete_state(0)[0] >= 3) throw std::runtime_error("sensor on fire");
        d->get_mutable_vector(0)[0] = c.get_discrete_state(0)[0] + 1;
      });
    }
  };
  DiagramBuilder builder;
  builder.AddSystem<Thrower>();
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(1.0);
  o.miss_policy = MissPolicy::kRunAll;  // the failing event is the 4th on a loaded machine too
  int safe_calls = 0;
  StopReason seen = StopReason::kNotStopped;
  o.safe_state = [&](const Context& c, StopReason r) {
    ++safe_calls;
    seen = r;
    EXPECT_EQ(c.get_time(), 3 * 0.005);  // the time of the failing event
  };
  RealtimeExecutor ex(*diagram, o);
  ExpectRunThrows(&ex, "sensor on fire");
  EXPECT_EQ(safe_calls, 1);
  EXPECT_EQ(seen, StopReason::kException);
  EXPECT_EQ(ex.stop_reason(), StopReason::kException);
  EXPECT_EQ(ex.Stats().discrete_updates, 3);  // the throwing call is not counted
}

TEST(RealtimeExecutorTest, SigintStopsTheLoopAndCallsSafeState) {
  DiagramBuilder builder;
  builder.AddSystem<SigintRaiser>(std::vector<double>{10});  // at the 10th update
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(5.0);
  int safe_calls = 0;
  o.safe_state = [&](const Context&, StopReason r) {
    ++safe_calls;
    EXPECT_EQ(r, StopReason::kSignal);
  };
  // Our own SIGINT handler must be back afterwards.
  static std::atomic<int> outer_hits{0};
  outer_hits = 0;
  struct sigaction outer {}, saved {};
  outer.sa_handler = [](int) { ++outer_hits; };
  sigemptyset(&outer.sa_mask);
  sigaction(SIGINT, &outer, &saved);
  {
    RealtimeExecutor ex(*diagram, o);
    const double w0 = MonotonicSeconds();
    EXPECT_EQ(ex.Run(), StopReason::kSignal);
    EXPECT_LT(MonotonicSeconds() - w0, 2.0);  // far less than the 5 s duration
    EXPECT_EQ(ex.stop_signal(), SIGINT);
    EXPECT_EQ(safe_calls, 1);
    EXPECT_EQ(ex.Stats().discrete_updates, 10);
  }
  EXPECT_EQ(outer_hits.load(), 0);
  raise(SIGINT);
  EXPECT_EQ(outer_hits.load(), 1);
  sigaction(SIGINT, &saved, nullptr);
}

// on_signal: the application answers a signal. Here the first SIGINT (at the 10th update) is
// answered by running on, the second (at the 20th) stops: the loop sees both, in order, with
// the context of their time, and only the stop calls the safe state.
TEST(RealtimeExecutorTest, OnSignalDecidesWhetherASignalStops) {
  DiagramBuilder builder;
  const auto* raiser = builder.AddSystem<SigintRaiser>(std::vector<double>{10, 20});
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(5.0);
  int safe_calls = 0;
  o.safe_state = [&](const Context&, StopReason r) {
    ++safe_calls;
    EXPECT_EQ(r, StopReason::kSignal);
  };
  std::vector<double> seen_at;  // the update count when each signal was answered
  o.on_signal = [&](const Context& root, int signo) {
    EXPECT_EQ(signo, SIGINT);
    seen_at.push_back(diagram->GetSubsystemContext(*raiser, root).get_discrete_state(0)[0]);
    return seen_at.size() >= 2;
  };
  RealtimeExecutor ex(*diagram, o);
  EXPECT_EQ(ex.Run(), StopReason::kSignal);
  EXPECT_EQ(ex.stop_signal(), SIGINT);
  EXPECT_EQ(safe_calls, 1);
  ASSERT_EQ(seen_at.size(), 2u);
  EXPECT_EQ(seen_at[0], 10.0);  // answered before the next update ran
  EXPECT_EQ(seen_at[1], 20.0);
  EXPECT_EQ(ex.Stats().discrete_updates, 20);
}

// A throwing on_signal stops the run as a throwing handler does: the safe state, then the
// exception out of Run().
TEST(RealtimeExecutorTest, AThrowingOnSignalStopsWithItsException) {
  DiagramBuilder builder;
  builder.AddSystem<Counter>(0.01, nullptr, nullptr);
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(0.0);
  o.run_until_stopped = true;
  StopReason seen = StopReason::kNotStopped;
  o.safe_state = [&](const Context&, StopReason r) { seen = r; };
  o.on_signal = [](const Context&, int) -> bool { throw std::runtime_error("no landing site"); };
  RealtimeExecutor ex(*diagram, o);
  std::thread t([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    raise(SIGTERM);
  });
  ExpectRunThrows(&ex, "no landing site");
  t.join();
  EXPECT_EQ(seen, StopReason::kException);
}

TEST(RealtimeExecutorTest, SigtermFromAnotherThreadStops) {
  DiagramBuilder builder;
  builder.AddSystem<Counter>(0.01, nullptr, nullptr);
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(0.0);
  o.run_until_stopped = true;
  bool safe = false;
  o.safe_state = [&](const Context&, StopReason) { safe = true; };
  RealtimeExecutor ex(*diagram, o);
  std::thread t([] {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    raise(SIGTERM);  // delivered to this thread; the flag stops the loop
  });
  EXPECT_EQ(ex.Run(), StopReason::kSignal);
  t.join();
  EXPECT_EQ(ex.stop_signal(), SIGTERM);
  EXPECT_TRUE(safe);
}

TEST(RealtimeExecutorTest, StatsAreFilledAndOrdered) {
  DiagramBuilder builder;
  builder.AddSystem<Counter>(1.0 / 400, nullptr, nullptr);
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(0.25);
  o.try_realtime_priority = true;  // may or may not be permitted: must not crash
  o.lock_memory = true;
  RealtimeExecutor ex(*diagram, o);
  ex.Run();
  const RealtimeStats& s = ex.Stats();
  EXPECT_GT(s.event_times, 0);
  EXPECT_EQ(s.lateness.count, s.event_times);
  EXPECT_GE(s.lateness.p50, 0.0);
  EXPECT_LE(s.lateness.p50, s.lateness.p99);
  EXPECT_LE(s.lateness.p99, s.lateness.max);
  EXPECT_GT(s.lateness.max, 0.0);  // a wake-up is never exactly on time
  EXPECT_GE(s.max_handler_duration, 0.0);
  EXPECT_GE(s.deadline_misses, 0);
  EXPECT_GE(s.overruns, 0);
  const RealtimeEnvironment& env = ex.environment();
  EXPECT_FALSE(env.description.empty());
  EXPECT_NE(env.description.find(env.sched_fifo ? "SCHED_FIFO" : "SCHED_OTHER"), std::string::npos);
  std::printf("environment: %s\n", env.description.c_str());
}

TEST(RealtimeExecutorTest, OverrunsAreCounted) {
  class Slow final : public LeafSystem {
   public:
    Slow() {
      DeclarePeriodicPublishEvent(0.002, 0.0, [](const Context&) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
      });
    }
  };
  DiagramBuilder builder;
  builder.AddSystem<Slow>();
  auto diagram = builder.Build();
  {
    RealtimeExecutorOptions o = Quiet(0.05);
    o.miss_policy = MissPolicy::kRunAll;
    RealtimeExecutor ex(*diagram, o);
    ex.Run();
    EXPECT_EQ(ex.Stats().publishes, 25);
    EXPECT_EQ(ex.Stats().overruns, 25);
    EXPECT_GE(ex.Stats().deadline_misses, 20);  // each starts after the next was due
    EXPECT_EQ(ex.Stats().skipped_events, 0);
  }
  {
    RealtimeExecutor ex(*diagram, Quiet(0.05));  // kSkipToNext
    ex.Run();
    EXPECT_EQ(ex.Stats().overruns, ex.Stats().publishes);
    EXPECT_LT(ex.Stats().publishes, 25);
    EXPECT_EQ(ex.Stats().publishes + ex.Stats().skipped_events, 25);
  }
}

TEST(RealtimeExecutorTest, StopBeforeRunReturnsAtOnceAndIsConsumed) {
  DiagramBuilder builder;
  builder.AddSystem<Counter>(0.01, nullptr, nullptr);
  auto diagram = builder.Build();
  RealtimeExecutorOptions o = Quiet(0.05);
  int safe_calls = 0;
  o.safe_state = [&](const Context&, StopReason r) {
    ++safe_calls;
    EXPECT_EQ(r, StopReason::kStopRequested);
  };
  RealtimeExecutor ex(*diagram, o);
  ex.Stop();
  EXPECT_EQ(ex.Run(), StopReason::kStopRequested);
  EXPECT_EQ(ex.Stats().event_times, 0);
  EXPECT_EQ(safe_calls, 1);
  // The next run goes on from the context's time (0 here) for the duration.
  EXPECT_EQ(ex.Run(), StopReason::kDuration);
  EXPECT_EQ(ex.Stats().discrete_updates, 5);
  EXPECT_EQ(safe_calls, 1);  // not called when the duration elapses
}

}  // namespace
}  // namespace spinner::systems
