// EventEngine, driven directly as a runner drives it: event times exactly offset + k * period
// over many periods, simultaneous (compute-then-commit) updates across blocks that read each
// other's state, unrestricted before discrete before publish, initialization events, the
// finite check, tracked leaves and the handler timer.
#include "spinner/diagrams/event_engine.h"

#include <cmath>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {
namespace {

// Runs the events due at the next event time, as the Simulator and the RealtimeExecutor do.
// Returns that time.
double RunNextEventTime(EventEngine* engine, Context* root, EventCounts* counts) {
  const double t = engine->NextEventTime();
  root->SetTime(t);
  EXPECT_TRUE(engine->CollectDue(t));
  engine->DispatchDue(counts);
  engine->AdvanceDue();
  return t;
}

// Records the context time of every periodic publish.
class Clock final : public LeafSystem {
 public:
  Clock(double period, double offset, std::vector<double>* times) {
    DeclarePeriodicPublishEvent(period, offset, [times](const Context& c) { times->push_back(c.get_time()); });
  }
};

TEST(EventEngineTest, EventTimesAreOffsetPlusKTimesPeriodOverManyPeriods) {
  // 0.1 and 0.0003 are not binary fractions: a running sum of the period drifts from k * period.
  constexpr double kPeriod = 0.1, kOffset = 0.0003;
  constexpr int kPeriods = 100000;
  std::vector<double> times;
  times.reserve(kPeriods);
  DiagramBuilder builder;
  builder.AddSystem<Clock>(kPeriod, kOffset, &times);
  auto diagram = builder.Build();
  auto context = diagram->CreateDefaultContext();
  EventEngine engine("test");
  engine.Bind(context.get());
  engine.Schedule(0.0);
  EventCounts counts;
  for (int k = 0; k < kPeriods; ++k) RunNextEventTime(&engine, context.get(), &counts);
  ASSERT_EQ(times.size(), static_cast<size_t>(kPeriods));
  double running_sum = kOffset;
  int sum_differs = 0;
  for (int k = 0; k < kPeriods; ++k) {
    ASSERT_EQ(times[static_cast<size_t>(k)], kOffset + static_cast<double>(k) * kPeriod) << "k = " << k;
    if (running_sum != times[static_cast<size_t>(k)]) ++sum_differs;
    running_sum += kPeriod;
  }
  EXPECT_GT(sum_differs, kPeriods / 2);  // the accumulation the engine avoids
  EXPECT_EQ(counts.event_times, kPeriods);
  EXPECT_EQ(counts.publishes, kPeriods);
}

TEST(EventEngineTest, ScheduleFindsTheFirstOccurrenceAtOrAfterT0) {
  std::vector<double> times;
  DiagramBuilder builder;
  builder.AddSystem<Clock>(0.1, 0.0003, &times);
  auto diagram = builder.Build();
  auto context = diagram->CreateDefaultContext();
  EventEngine engine("test");
  engine.Bind(context.get());
  const double t_500 = 0.0003 + 500 * 0.1;
  engine.Schedule(t_500);
  EXPECT_EQ(engine.scheduled()[0].k, 500);
  EXPECT_EQ(engine.NextEventTime(), t_500);
  engine.Schedule(t_500 * (1.0 + 1e-14));  // the same time, within the tolerance
  EXPECT_EQ(engine.scheduled()[0].k, 500);
  engine.Schedule(std::nextafter(t_500, 0.0));
  EXPECT_EQ(engine.scheduled()[0].k, 500);
  engine.Schedule(t_500 + 1e-9);  // past it
  EXPECT_EQ(engine.scheduled()[0].k, 501);
  engine.Schedule(0.0);
  EXPECT_EQ(engine.scheduled()[0].k, 0);
  EXPECT_EQ(engine.NextEventTime(), 0.0003);
}

TEST(EventEngineTest, EventsOfDifferentPeriodsShareTheirCommonTimes) {
  std::vector<double> fast, slow;
  DiagramBuilder builder;
  builder.AddSystem<Clock>(0.25, 0.0, &fast);
  builder.AddSystem<Clock>(0.5, 0.0, &slow);
  auto diagram = builder.Build();
  auto context = diagram->CreateDefaultContext();
  EventEngine engine("test");
  engine.Bind(context.get());
  engine.Schedule(0.0);
  EventCounts counts;
  while (engine.NextEventTime() < 2.0) RunNextEventTime(&engine, context.get(), &counts);
  EXPECT_EQ(fast.size(), 8u);
  EXPECT_EQ(slow.size(), 4u);
  EXPECT_EQ(counts.event_times, 8);  // 0, 0.25, ..., 1.75: the slow times are among them
  EXPECT_EQ(counts.publishes, 12);
}

// x <- k * (the other block's state) + c, as a discrete or an unrestricted update at 1 Hz; its
// state is its output. Publishes record what they see, into a shared trace.
class Mirror final : public LeafSystem {
 public:
  Mirror(EventKind kind, double k, double c, double x0, std::vector<std::string>* trace = nullptr)
      : k_(k), c_(c), trace_(trace) {
    DeclareVectorInputPort("other", 1);
    DeclareDiscreteState(Eigen::VectorXd::Constant(1, x0));
    DeclareVectorOutputPort("x", 1, &Mirror::CalcX, OutputDependence::kStateOnly);
    if (kind == EventKind::kDiscreteUpdate) {
      DeclarePeriodicDiscreteUpdateEvent(1.0, 0.0, [this](const Context& ctx, DiscreteValues* next) {
        next->get_mutable_vector(0)[0] = k_ * get_input_port(0).Eval(ctx)[0] + c_;
      });
    } else {
      DeclarePeriodicUnrestrictedUpdateEvent(1.0, 0.0, [this](const Context& ctx, State* next) {
        next->get_mutable_discrete_state(0)[0] = k_ * get_input_port(0).Eval(ctx)[0] + c_;
      });
    }
    if (trace_ != nullptr) {
      DeclarePeriodicPublishEvent(1.0, 0.0, [this](const Context& ctx) {
        trace_->push_back(get_name() + " sees " + std::to_string(static_cast<int>(ctx.get_discrete_state(0)[0])) +
                          " and " + std::to_string(static_cast<int>(get_input_port(0).Eval(ctx)[0])));
      });
    }
  }

 private:
  void CalcX(const Context& ctx, Eigen::VectorXd* x) const { *x = ctx.get_discrete_state(0); }
  double k_, c_;
  std::vector<std::string>* trace_;
};

struct TwoMirrors {
  std::unique_ptr<Diagram> diagram;
  std::unique_ptr<Context> context;
  const Mirror* a;
  const Mirror* b;
  double x(const Mirror* m) const { return diagram->GetSubsystemContext(*m, *context).get_discrete_state(0)[0]; }
};

// a <- b + 1 and b <- 2 a, from a = 1, b = 10, each block reading the other's state.
TwoMirrors MakeTwoMirrors(EventKind kind_a, EventKind kind_b, std::vector<std::string>* trace = nullptr) {
  DiagramBuilder builder;
  auto* a = builder.AddNamedSystem<Mirror>("a", kind_a, 1.0, 1.0, 1.0, trace);
  auto* b = builder.AddNamedSystem<Mirror>("b", kind_b, 2.0, 0.0, 10.0, trace);
  builder.Connect(b->get_output_port(0), a->get_input_port(0));
  builder.Connect(a->get_output_port(0), b->get_input_port(0));
  TwoMirrors m{builder.Build(), nullptr, a, b};
  m.context = m.diagram->CreateDefaultContext();
  return m;
}

TEST(EventEngineTest, DiscreteUpdatesAcrossBlocksAreComputedThenCommitted) {
  TwoMirrors m = MakeTwoMirrors(EventKind::kDiscreteUpdate, EventKind::kDiscreteUpdate);
  EventEngine engine("test");
  engine.Bind(m.context.get());
  engine.Schedule(0.0);
  EventCounts counts;
  RunNextEventTime(&engine, m.context.get(), &counts);
  // Both read the old values: a = 10 + 1, b = 2 * 1 (one after the other would give b = 22,
  // or a = 3).
  EXPECT_EQ(m.x(m.a), 11.0);
  EXPECT_EQ(m.x(m.b), 2.0);
  RunNextEventTime(&engine, m.context.get(), &counts);
  EXPECT_EQ(m.x(m.a), 3.0);
  EXPECT_EQ(m.x(m.b), 22.0);
  EXPECT_EQ(counts.discrete_updates, 4);
  EXPECT_EQ(counts.event_times, 2);
}

TEST(EventEngineTest, UnrestrictedUpdatesAcrossBlocksAreComputedThenCommitted) {
  TwoMirrors m = MakeTwoMirrors(EventKind::kUnrestrictedUpdate, EventKind::kUnrestrictedUpdate);
  EventEngine engine("test");
  engine.Bind(m.context.get());
  engine.Schedule(0.0);
  EventCounts counts;
  RunNextEventTime(&engine, m.context.get(), &counts);
  EXPECT_EQ(m.x(m.a), 11.0);
  EXPECT_EQ(m.x(m.b), 2.0);
  EXPECT_EQ(counts.unrestricted_updates, 2);
}

TEST(EventEngineTest, UnrestrictedUpdatesCommitBeforeDiscreteUpdatesRun) {
  // a is an unrestricted update, b a discrete one: b reads a's committed new value.
  TwoMirrors m = MakeTwoMirrors(EventKind::kUnrestrictedUpdate, EventKind::kDiscreteUpdate);
  EventEngine engine("test");
  engine.Bind(m.context.get());
  engine.Schedule(0.0);
  EventCounts counts;
  ASSERT_TRUE(engine.CollectDue(0.0));
  const EventEngine::DispatchResult result = engine.DispatchDue(&counts);
  EXPECT_TRUE(result.updated);
  EXPECT_FALSE(result.tracked_changed);  // nothing tracked
  EXPECT_EQ(m.x(m.a), 11.0);
  EXPECT_EQ(m.x(m.b), 22.0);
}

TEST(EventEngineTest, PublishesRunAfterEveryUpdateAndSeeTheNewState) {
  std::vector<std::string> trace;
  TwoMirrors m = MakeTwoMirrors(EventKind::kDiscreteUpdate, EventKind::kDiscreteUpdate, &trace);
  EventEngine engine("test");
  engine.Bind(m.context.get());
  engine.Schedule(0.0);
  EventCounts counts;
  RunNextEventTime(&engine, m.context.get(), &counts);
  // a publishes before b updates in leaf order, yet it sees b's new state.
  const std::vector<std::string> expected = {"a sees 11 and 2", "b sees 2 and 11"};
  EXPECT_EQ(trace, expected);
  EXPECT_EQ(counts.publishes, 2);
}

TEST(EventEngineTest, InitializationEventsAreSimultaneous) {
  class Init final : public LeafSystem {
   public:
    Init(double k, double x0) {
      DeclareVectorInputPort("other", 1);
      DeclareDiscreteState(Eigen::VectorXd::Constant(1, x0));
      DeclareVectorOutputPort("x", 1, [](const Context& c, Eigen::VectorXd* x) { *x = c.get_discrete_state(0); },
                              OutputDependence::kStateOnly);
      DeclareInitializationEvent([this, k](const Context& c, State* next) {
        next->get_mutable_discrete_state(0)[0] = k * get_input_port(0).Eval(c)[0];
      });
    }
  };
  DiagramBuilder builder;
  auto* a = builder.AddSystem<Init>(3.0, 1.0);
  auto* b = builder.AddSystem<Init>(5.0, 2.0);
  builder.Connect(b->get_output_port(0), a->get_input_port(0));
  builder.Connect(a->get_output_port(0), b->get_input_port(0));
  auto diagram = builder.Build();
  auto context = diagram->CreateDefaultContext();
  EventEngine engine("test");
  engine.Bind(context.get());
  EventCounts counts;
  engine.RunInitializationEvents(&counts);
  EXPECT_EQ(diagram->GetSubsystemContext(*a, *context).get_discrete_state(0)[0], 6.0);  // 3 * 2
  EXPECT_EQ(diagram->GetSubsystemContext(*b, *context).get_discrete_state(0)[0], 5.0);  // 5 * 1
  EXPECT_EQ(counts.initialization_events, 2);
}

// x <- u (an input, exported and fixed) at 1 Hz.
class Copy final : public LeafSystem {
 public:
  Copy() {
    DeclareVectorInputPort("u", 1);
    DeclareDiscreteState(Eigen::VectorXd::Constant(1, 1.0));
    DeclarePeriodicDiscreteUpdateEvent(1.0, 0.0, [this](const Context& c, DiscreteValues* next) {
      next->get_mutable_vector(0)[0] = get_input_port(0).Eval(c)[0];
    });
  }
};

struct TwoCopies {
  std::unique_ptr<Diagram> diagram;
  std::unique_ptr<Context> context;
  const Copy* first;
  const Copy* second;
  double x(const Copy* c) const { return diagram->GetSubsystemContext(*c, *context).get_discrete_state(0)[0]; }
  void Fix(const Copy* c, double u) {
    diagram->get_input_port(c == first ? 0 : 1).FixValue(context.get(), Eigen::VectorXd::Constant(1, u));
  }
};

TwoCopies MakeTwoCopies() {
  DiagramBuilder builder;
  auto* first = builder.AddNamedSystem<Copy>("first");
  auto* second = builder.AddNamedSystem<Copy>("second");
  builder.ExportInput(first->get_input_port(0), "u_first");
  builder.ExportInput(second->get_input_port(0), "u_second");
  TwoCopies t{builder.Build(), nullptr, first, second};
  t.context = t.diagram->CreateDefaultContext();
  return t;
}

TEST(EventEngineTest, ANonFiniteUpdateThrowsBeforeAnythingIsCommitted) {
  TwoCopies t = MakeTwoCopies();
  t.Fix(t.first, 7.0);
  t.Fix(t.second, std::nan(""));
  EventEngine engine("test");
  engine.Bind(t.context.get());
  engine.Schedule(0.0);
  EventCounts counts;
  ASSERT_TRUE(engine.CollectDue(0.0));
  try {
    engine.DispatchDue(&counts);
    FAIL() << "expected std::runtime_error";
  } catch (const std::runtime_error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("system '::diagram::second'"), std::string::npos) << what;
    EXPECT_NE(what.find("group 0 index 0"), std::string::npos) << what;
    EXPECT_NE(what.find("at t = 0"), std::string::npos) << what;
  }
  EXPECT_EQ(t.x(t.first), 1.0);  // not committed either
  EXPECT_EQ(t.x(t.second), 1.0);
  EXPECT_EQ(counts.discrete_updates, 2);
  // Without the check the values are committed as computed.
  engine.set_check_finite(false);
  engine.DispatchDue(&counts);
  EXPECT_EQ(t.x(t.first), 7.0);
  EXPECT_TRUE(std::isnan(t.x(t.second)));
}

TEST(EventEngineTest, ReportsChangesOfTrackedLeavesOnly) {
  TwoCopies t = MakeTwoCopies();
  t.Fix(t.first, 1.0);   // first's update does not change its state
  t.Fix(t.second, 2.0);  // second's does
  EventEngine engine("test");
  engine.Bind(t.context.get());
  EXPECT_THROW(engine.set_tracked_leaves({true}), std::logic_error);  // one flag per leaf
  EventCounts counts;
  auto dispatch_at_zero = [&](std::vector<bool> tracked) {
    engine.set_tracked_leaves(std::move(tracked));
    t.context->SetTime(0.0);
    engine.Schedule(0.0);
    engine.CollectDue(0.0);
    return engine.DispatchDue(&counts);
  };
  EXPECT_FALSE(dispatch_at_zero({true, false}).tracked_changed);
  t.Fix(t.second, 3.0);
  EXPECT_TRUE(dispatch_at_zero({false, true}).tracked_changed);
  t.Fix(t.second, 4.0);
  const EventEngine::DispatchResult untracked = dispatch_at_zero({});
  EXPECT_TRUE(untracked.updated);
  EXPECT_FALSE(untracked.tracked_changed);
}

TEST(EventEngineTest, TheHandlerTimerSeesEveryHandlerWithItsPeriod) {
  class Recorder final : public EventEngine::HandlerTimer {
   public:
    void HandlerStarted() override { ++started; }
    void HandlerFinished(double period) override { periods.push_back(period); }
    int started = 0;
    std::vector<double> periods;
  };
  class Mixed final : public LeafSystem {
   public:
    Mixed() {
      DeclareDiscreteState(1);
      DeclarePeriodicUnrestrictedUpdateEvent(0.5, 0.0, [](const Context&, State*) {});
      DeclarePeriodicDiscreteUpdateEvent(0.25, 0.0, [](const Context&, DiscreteValues*) {});
      DeclarePeriodicPublishEvent(0.125, 0.0, [](const Context&) {});
      DeclarePerStepPublishEvent([](const Context&) {});
      DeclareInitializationEvent([](const Context&, State*) {});
    }
  };
  Mixed leaf;
  auto context = leaf.CreateDefaultContext();
  EventEngine engine("test");
  engine.Bind(context.get());
  Recorder timer;
  engine.set_handler_timer(&timer);
  EventCounts counts;
  engine.RunInitializationEvents(&counts);
  engine.Schedule(0.0);
  RunNextEventTime(&engine, context.get(), &counts);
  engine.RunPerStepPublishes(&counts);  // not timed
  EXPECT_EQ(timer.started, 4);
  const std::vector<double> expected = {INFINITY, 0.5, 0.25, 0.125};
  EXPECT_EQ(timer.periods, expected);
  EXPECT_EQ(counts.per_step_publishes, 1);
}

TEST(EventEngineTest, CheckInputsNamesTheUnsetPort) {
  TwoCopies t = MakeTwoCopies();
  EventEngine engine("test");
  engine.Bind(t.context.get());
  try {
    engine.CheckInputs("Runner::Start", "starting");
    FAIL() << "expected std::logic_error";
  } catch (const std::logic_error& e) {
    const std::string what = e.what();
    EXPECT_EQ(what.rfind("Runner::Start: ", 0), 0u) << what;
    EXPECT_NE(what.find("u_first"), std::string::npos) << what;
    EXPECT_NE(what.find("has no value; fix it with FixValue before starting"), std::string::npos) << what;
  }
  t.Fix(t.first, 0.0);
  t.Fix(t.second, 0.0);
  EXPECT_NO_THROW(engine.CheckInputs("Runner::Start", "starting"));
  EXPECT_EQ(engine.FindLeaf(*t.second), 1);
  EXPECT_EQ(engine.FindLeaf(*t.diagram), -1);
}

}  // namespace
}  // namespace spinner::systems
