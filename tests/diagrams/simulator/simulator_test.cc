// The Simulator's step loop: integration order against closed forms, event
// timing and ordering, non-finite values, and statistics.
#include "spinner/diagrams/simulator/simulator.h"

#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/explicit_euler_integrator.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {
namespace {

// xdot = A x for a 1x1 (decay) or 2x2 (oscillator) A.
class Linear final : public LeafSystem {
 public:
  Linear(Eigen::MatrixXd A, Eigen::VectorXd x0) : A_(std::move(A)) {
    DeclareContinuousState(x0, 0, 0, static_cast<int>(x0.size()));
  }

 private:
  void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
    d->get_mutable_vector().noalias() = A_ * c.get_continuous_state_vector();
  }
  Eigen::MatrixXd A_;
};

double FinalError(const Eigen::MatrixXd& A, const Eigen::VectorXd& x0, double t_end,
                  const Eigen::VectorXd& exact, std::unique_ptr<Integrator> integrator) {
  Linear sys(A, x0);
  Simulator sim(sys);
  sim.set_integrator(std::move(integrator));
  sim.AdvanceTo(t_end);
  EXPECT_EQ(sim.get_context().get_time(), t_end);
  return (sim.get_context().get_continuous_state_vector() - exact).norm();
}

TEST(SimulatorTest, Rk4IsFourthOrderOnDecayAndOscillator) {
  const Eigen::MatrixXd decay = Eigen::MatrixXd::Constant(1, 1, -1.0);
  Eigen::MatrixXd osc(2, 2);
  osc << 0.0, 1.0, -1.0, 0.0;  // x'' = -x
  const Eigen::VectorXd x1 = Eigen::VectorXd::Constant(1, 1.0);
  const Eigen::VectorXd x2 = Eigen::Vector2d(1.0, 0.0);
  const double T = 2.0;
  const Eigen::VectorXd decay_exact = Eigen::VectorXd::Constant(1, std::exp(-T));
  const Eigen::VectorXd osc_exact = Eigen::Vector2d(std::cos(T), -std::sin(T));
  for (double h : {0.1, 0.05, 0.025}) {
    const double e1 = FinalError(decay, x1, T, decay_exact, std::make_unique<RungeKutta4Integrator>(h));
    const double e2 = FinalError(decay, x1, T, decay_exact, std::make_unique<RungeKutta4Integrator>(h / 2));
    EXPECT_NEAR(e1 / e2, 16.0, 1.0) << "decay, h = " << h;
    const double o1 = FinalError(osc, x2, T, osc_exact, std::make_unique<RungeKutta4Integrator>(h));
    const double o2 = FinalError(osc, x2, T, osc_exact, std::make_unique<RungeKutta4Integrator>(h / 2));
    EXPECT_NEAR(o1 / o2, 16.0, 1.0) << "oscillator, h = " << h;
  }
  // And it converges to the closed form.
  EXPECT_LT(FinalError(osc, x2, T, osc_exact, std::make_unique<RungeKutta4Integrator>(1e-3)), 1e-12);
}

TEST(SimulatorTest, EulerIsFirstOrder) {
  const Eigen::MatrixXd decay = Eigen::MatrixXd::Constant(1, 1, -1.0);
  const Eigen::VectorXd x1 = Eigen::VectorXd::Constant(1, 1.0);
  const Eigen::VectorXd exact = Eigen::VectorXd::Constant(1, std::exp(-1.0));
  for (double h : {0.01, 0.005}) {
    const double e1 = FinalError(decay, x1, 1.0, exact, std::make_unique<ExplicitEulerIntegrator>(h));
    const double e2 = FinalError(decay, x1, 1.0, exact, std::make_unique<ExplicitEulerIntegrator>(h / 2));
    EXPECT_NEAR(e1 / e2, 2.0, 0.05);
  }
}

TEST(SimulatorTest, StepsLandExactlyOnEventTimes) {
  // h = 0.03 does not divide 0.1: steps are shortened to land on the events.
  class Sampler final : public LeafSystem {
   public:
    Sampler() {
      DeclareContinuousState(Eigen::VectorXd::Constant(1, 1.0), 0, 0, 1);
      DeclarePeriodicPublishEvent(0.1, 0.0, [this](const Context& c) {
        times.push_back(c.get_time());
        values.push_back(c.get_continuous_state()[0]);
      });
    }
    void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
      (*d)[0] = -c.get_continuous_state()[0];
    }
    mutable std::vector<double> times, values;
  };
  Sampler s;
  Simulator sim(s);
  sim.ResetIntegrator<RungeKutta4Integrator>(0.03);
  sim.AdvanceTo(1.0);
  ASSERT_EQ(s.times.size(), 10u);
  for (size_t k = 0; k < s.times.size(); ++k) {
    EXPECT_EQ(s.times[k], 0.1 * static_cast<double>(k));
    EXPECT_NEAR(s.values[k], std::exp(-s.times[k]), 1e-7);
  }
}

// Records every event: kind and time.
class EventRecorder final : public LeafSystem {
 public:
  struct Spec {
    double period, offset;
    EventKind kind;
  };
  explicit EventRecorder(std::vector<Spec> specs) : specs_(std::move(specs)) {
    set_name("recorder");
    counter_ = DeclareDiscreteState(1);
    log_ = DeclareScratch(std::vector<std::pair<int, double>>());
    for (size_t i = 0; i < specs_.size(); ++i) {
      const int id = static_cast<int>(i);
      const Spec& s = specs_[i];
      if (s.kind == EventKind::kDiscreteUpdate) {
        DeclarePeriodicDiscreteUpdateEvent(s.period, s.offset,
                                           [this, id](const Context& c, DiscreteValues* next) {
                                             Log(c).emplace_back(id, c.get_time());
                                             next->get_mutable_vector(0)[0] =
                                                 c.get_discrete_state(0)[0] + 1.0;
                                           });
      } else if (s.kind == EventKind::kPublish) {
        DeclarePeriodicPublishEvent(s.period, s.offset, [this, id](const Context& c) {
          Log(c).emplace_back(id, c.get_time());
          published_counter.push_back(c.get_discrete_state(0)[0]);
        });
      } else {
        DeclarePeriodicUnrestrictedUpdateEvent(s.period, s.offset,
                                               [this, id](const Context& c, State*) {
                                                 Log(c).emplace_back(id, c.get_time());
                                               });
      }
    }
  }
  std::vector<std::pair<int, double>>& Log(const Context& c) const {
    return c.get_mutable_scratch<std::vector<std::pair<int, double>>>(log_);
  }
  mutable std::vector<double> published_counter;

 private:
  std::vector<Spec> specs_;
  int counter_, log_;
};

TEST(SimulatorTest, PeriodicEventsFireAtExactTimesOverLongRuns) {
  const std::vector<EventRecorder::Spec> specs = {
      {0.005, 0.0, EventKind::kDiscreteUpdate},   // 200 Hz
      {0.003, 0.001, EventKind::kPublish},
      {0.1, 0.05, EventKind::kUnrestrictedUpdate},
      {1.0 / 3.0, 0.0, EventKind::kPublish},
  };
  EventRecorder r(specs);
  Simulator sim(r);
  sim.AdvanceTo(100.0);
  std::vector<long long> count(specs.size(), 0);
  for (const auto& [id, t] : r.Log(sim.get_context())) {
    const auto& s = specs[static_cast<size_t>(id)];
    const long long k = count[static_cast<size_t>(id)]++;
    // Exactly t_k, or the time of a coincident event (within 1e-12 relative),
    // whichever the simulator reached first. Never an accumulated sum.
    const double t_k = s.offset + static_cast<double>(k) * s.period;
    ASSERT_NEAR(t, t_k, 1e-12 * std::max(1.0, t_k)) << "event " << id << " #" << k;
  }
  EXPECT_EQ(count[0], 20000);  // [0, 100): t = 100 is left for the next AdvanceTo
  EXPECT_EQ(count[1], 33333);  // 0.001 + 0.003 k < 100  ->  k <= 33332
  EXPECT_EQ(count[2], 1000);
  EXPECT_EQ(count[3], 300);    // k/3 < 100 -> k < 300
  EXPECT_EQ(sim.get_context().get_discrete_state(0)[0], 20000.0);
  EXPECT_EQ(sim.get_statistics().discrete_updates, 20000);
  EXPECT_EQ(sim.get_statistics().publishes, 33333 + 300);
  EXPECT_EQ(sim.get_statistics().unrestricted_updates, 1000);
  // The events at t = 100 fire when asked.
  sim.AdvancePendingEvents();
  EXPECT_EQ(sim.get_context().get_discrete_state(0)[0], 20001.0);
  EXPECT_EQ(r.Log(sim.get_context()).back().second, 100.0);
}

TEST(SimulatorTest, LoneEventTimesAreExactlyOffsetPlusKPeriod) {
  // A running sum of 0.005 drifts by ~1e-12 over 20,000 additions; t_k does not.
  for (const auto& spec : {EventRecorder::Spec{0.005, 0.0, EventKind::kDiscreteUpdate},
                           EventRecorder::Spec{0.001, 0.0007, EventKind::kPublish}}) {
    EventRecorder r({spec});
    Simulator sim(r);
    sim.AdvanceTo(100.0);
    const auto& log = r.Log(sim.get_context());
    ASSERT_EQ(log.size(), static_cast<size_t>(std::ceil((100.0 - spec.offset) / spec.period)));
    for (size_t k = 0; k < log.size(); ++k) {
      ASSERT_EQ(log[k].second, spec.offset + static_cast<double>(k) * spec.period) << k;
    }
  }
}

TEST(SimulatorTest, EventAtTimeZeroAndUpdateBeforePublish) {
  EventRecorder r({{0.1, 0.0, EventKind::kDiscreteUpdate}, {0.1, 0.0, EventKind::kPublish}});
  Simulator sim(r);
  sim.Initialize();
  EXPECT_TRUE(r.Log(sim.get_context()).empty());  // nothing fires in Initialize
  sim.AdvanceTo(0.35);
  const auto& log = r.Log(sim.get_context());
  ASSERT_EQ(log.size(), 8u);
  EXPECT_EQ(log[0], std::make_pair(0, 0.0));  // the update at t = 0...
  EXPECT_EQ(log[1], std::make_pair(1, 0.0));  // ...then the publish at t = 0
  // Each publish sees the update made at its own time.
  EXPECT_EQ(r.published_counter, (std::vector<double>{1.0, 2.0, 3.0, 4.0}));
}

TEST(SimulatorTest, AdvanceToIsResumable) {
  // Many short AdvanceTo calls give the same events as one long one.
  EventRecorder a({{0.01, 0.0, EventKind::kDiscreteUpdate}});
  EventRecorder b({{0.01, 0.0, EventKind::kDiscreteUpdate}});
  Simulator sa(a), sb(b);
  sa.AdvanceTo(1.0);
  for (int i = 1; i <= 1000; ++i) sb.AdvanceTo(i * 0.001);
  EXPECT_EQ(a.Log(sa.get_context()), b.Log(sb.get_context()));
  EXPECT_EQ(a.Log(sa.get_context()).size(), 100u);
}

TEST(SimulatorTest, NonFiniteDiscreteUpdateStopsTheRun) {
  class Blowup final : public LeafSystem {
   public:
    Blowup() {
      set_name("blowup");
      DeclareDiscreteState(Eigen::Vector2d(1.0, 1.0));
      DeclarePeriodicDiscreteUpdateEvent(0.25, 0.0, [](const Context& c, DiscreteValues* next) {
        next->get_mutable_vector(0)[1] = c.get_time() >= 0.5 ? std::nan("") : 1.0;
      });
    }
  };
  Blowup b;
  Simulator sim(b);
  try {
    sim.AdvanceTo(1.0);
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("system '::blowup'"), std::string::npos) << msg;
    EXPECT_NE(msg.find("group 0 index 1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("t = 0.5"), std::string::npos) << msg;
  }
  // The bad value was not committed.
  EXPECT_EQ(sim.get_context().get_discrete_state(0)[1], 1.0);
}

TEST(SimulatorTest, NonFiniteDerivativeStopsTheRun) {
  class Singular final : public LeafSystem {
   public:
    Singular() {
      set_name("singular");
      DeclareContinuousState(Eigen::VectorXd::Constant(1, 1.0), 0, 0, 1);
    }
    void DoCalcTimeDerivatives(const Context& c, ContinuousState* d) const override {
      (*d)[0] = 1.0 / (0.5 - c.get_time()) * (c.get_time() >= 0.5 ? std::nan("") : 1.0);
    }
  };
  DiagramBuilder builder;
  builder.AddSystem<Singular>();
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  sim.ResetIntegrator<ExplicitEulerIntegrator>(0.125);
  try {
    sim.AdvanceTo(1.0);
    FAIL();
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("continuous state 0 (z[0]) of system '::diagram::singular'"),
              std::string::npos) << msg;
    EXPECT_NE(msg.find("at t = 0.5"), std::string::npos) << msg;
  }
}

TEST(SimulatorTest, InitializationPerStepAndForcedPublish) {
  class Hooks final : public LeafSystem {
   public:
    Hooks() {
      DeclareContinuousState(1, 0, 0);
      DeclareDiscreteState(1);
      DeclareInitializationEvent([this](const Context&, State* s) {
        ++init;
        s->get_mutable_discrete_state(0)[0] = 42.0;
        s->get_mutable_continuous_state()[0] = 3.0;
      });
      DeclarePerStepPublishEvent([this](const Context&) { ++steps; });
      DeclareForcedPublishEvent([this](const Context&) { ++forced; });
    }
    void DoCalcTimeDerivatives(const Context&, ContinuousState* d) const override { (*d)[0] = 1.0; }
    mutable int init = 0, steps = 0, forced = 0;
  };
  Hooks h;
  Simulator sim(h);
  sim.ResetIntegrator<RungeKutta4Integrator>(0.1);
  sim.AdvanceTo(1.0);
  EXPECT_EQ(h.init, 1);
  EXPECT_EQ(sim.get_context().get_discrete_state(0)[0], 42.0);
  EXPECT_NEAR(sim.get_context().get_continuous_state()[0], 4.0, 1e-12);
  EXPECT_EQ(sim.get_statistics().steps, 10);
  EXPECT_EQ(h.steps, 11);  // Initialize + one per step
  EXPECT_EQ(sim.get_integrator().statistics().rhs_evals, 40);
  h.ForcedPublish(sim.get_context());
  EXPECT_EQ(h.forced, 1);
}

TEST(SimulatorTest, RejectsBadTargets) {
  EventRecorder r({});
  Simulator sim(r);
  sim.AdvanceTo(1.0);
  EXPECT_THROW(sim.AdvanceTo(0.5), std::logic_error);
  EXPECT_THROW(sim.AdvanceTo(std::nan("")), std::logic_error);
  EXPECT_THROW(RungeKutta4Integrator(0.0), std::invalid_argument);
  EXPECT_THROW(RungeKutta4Integrator(-1.0), std::invalid_argument);
}

}  // namespace
}  // namespace spinner::systems
