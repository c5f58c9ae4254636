// RealtimeExecutor jitter at 400 Hz: a small diagram (a
// discrete controller-like update and a publish) runs for 5 s, idle and then
// with another core loaded by a busy thread; prints lateness (actual start
// minus the absolute deadline) p50/p99/max in microseconds, deadline misses,
// overruns, and whether SCHED_FIFO and mlockall were granted.
//
//   bench_realtime [seconds]   (default 5)
#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include <Eigen/Core>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/realtime/realtime_executor.h"
#include "spinner/systems/framework/leaf_system.h"

namespace {

using namespace spinner::systems;

// A 12-state discrete filter: a stand-in for a controller's per-tick work.
class Filter final : public LeafSystem {
 public:
  explicit Filter(double period) {
    DeclareDiscreteState(Eigen::VectorXd::Zero(12));
    DeclarePeriodicDiscreteUpdateEvent(period, 0.0, [](const Context& c, DiscreteValues* d) {
      const Eigen::VectorXd& x = c.get_discrete_state(0);
      Eigen::VectorXd& y = d->get_mutable_vector(0);
      for (int i = 0; i < y.size(); ++i) y[i] = 0.9 * x[i] + 0.1 * static_cast<double>(i) + 1e-3 * c.get_time();
    });
    DeclarePeriodicPublishEvent(period, 0.0, [](const Context& c) {
      volatile double sink = c.get_discrete_state(0).sum();
      (void)sink;
    });
  }
};

void Report(const char* label, const RealtimeExecutor& ex) {
  const RealtimeStats& s = ex.Stats();
  std::printf("%-30s events %lld  jitter p50 %7.1f us  p99 %7.1f us  max %8.1f us  mean %6.1f us  "
              "misses %lld  overruns %lld  skipped %lld  max handler %.1f us\n",
              label, s.event_times, s.lateness.p50 * 1e6, s.lateness.p99 * 1e6, s.lateness.max * 1e6,
              s.lateness.mean * 1e6, s.deadline_misses, s.overruns, s.skipped_events,
              s.max_handler_duration * 1e6);
}

}  // namespace

int main(int argc, char** argv) {
  const double seconds = argc > 1 ? std::atof(argv[1]) : 5.0;
  const double period = 1.0 / 400;
  const unsigned cores = std::thread::hardware_concurrency();
  std::printf("bench_realtime: 400 Hz for %.1f s per run, %u hardware threads\n", seconds, cores);

  DiagramBuilder builder;
  builder.AddSystem<Filter>(period);
  auto diagram = builder.Build();
  RealtimeExecutorOptions options;
  options.duration = seconds;

  {
    RealtimeExecutor ex(*diagram, options);
    ex.Run();
    std::printf("environment: %s\n", ex.environment().description.c_str());
    Report("idle", ex);
  }
  {
    // With a message event registered the loop waits in poll() on an
    // absolute timerfd and the eventfd instead of clock_nanosleep.
    RealtimeExecutor ex(*diagram, options);
    ex.AddMessageHandler([](Context&) {});
    ex.Run();
    Report("idle, timerfd+eventfd wait", ex);
  }
  {
    // Busy threads on the other core(s): one per hardware thread but one.
    std::atomic<bool> stop{false};
    const unsigned n = cores > 1 ? cores - 1 : 1;
    std::vector<std::thread> busy;
    for (unsigned i = 0; i < n; ++i) {
      busy.emplace_back([&stop] {
        volatile unsigned long long x = 0;
        while (!stop.load(std::memory_order_relaxed)) x = x + 1;
      });
    }
    RealtimeExecutor ex(*diagram, options);
    ex.Run();
    stop = true;
    for (auto& t : busy) t.join();
    char label[64];
    std::snprintf(label, sizeof label, "loaded (%u busy thread%s)", n, n == 1 ? "" : "s");
    Report(label, ex);
  }
  return 0;
}
