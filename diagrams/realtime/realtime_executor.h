#pragma once
/// @file
/// RealtimeExecutor: runs a diagram's events against the wall clock
/// (CLOCK_MONOTONIC), for hardware. The same diagram the Simulator runs; only
/// the executor (and the blocks at the diagram's edges) change.
///
/// Semantics: the Simulator's event handling, from the same EventEngine:
///  - periodic events fire at nominal times t_k = offset + k * period (from k,
///    never accumulated); the context's time is set to the nominal t_k, and the
///    event is started at the absolute wall deadline w0 + (t_k - t_start)
///    (clock_nanosleep(TIMER_ABSTIME), or an absolute timerfd when message
///    events are registered): no drift accumulates;
///  - at one nominal time: all unrestricted updates (simultaneous: computed
///    from the same state, then committed), then all discrete updates (same),
///    then all publishes; then the per-step publishes (each event time is a
///    "step": there is nothing to integrate);
///  - initialization events run once, at the start of the first Run();
///  - unlike the Simulator, updates are not checked for NaN or infinity: the
///    values reach the blocks at the diagram's edges as computed;
///  - events due exactly at the end of the duration are not run (like
///    Simulator::AdvanceTo).
///
/// Message-triggered events ("an input block has news", as Drake's LCM
/// interface does): register a handler with AddMessageHandler() or an
/// unrestricted update of one leaf with AddMessageUpdate(); any thread (or a
/// signal handler) calls Notify(id), which wakes the loop (an eventfd) to run
/// it as soon as the current event finishes. Its context time is the elapsed
/// wall time since the start (never less than the last time set).
///
/// A system with continuous state (or witness functions) is refused at
/// construction: there is nothing to integrate on hardware.
///
/// Execution groups (execution_group.h, async_updates.h): the blocks the diagram assigns to a
/// group run their periodic updates on the group's worker thread (its priority and CPU), so the
/// loop thread -- the fast chain and every block in no group -- never waits for them. A block's
/// update reads its inputs when it comes due (a snapshot, on the loop thread), computes on its
/// worker, and is published on the loop thread as soon as it finishes (the worker wakes the
/// loop), stamped with its trigger time; consumers read the last published value. Each group's
/// triggers, skips (its previous result not yet published), late results (past the deadline)
/// and latencies are in RealtimeStats::groups. A block that cannot run asynchronously is refused
/// at construction, naming it. The workers are started by Run() and joined before it returns
/// (an update in progress finishes first, after the safe state was commanded).
///
/// Stopping: after `duration` of nominal time, on Stop() (thread-safe), on
/// SIGINT/SIGTERM (handlers installed with sigaction for the duration of
/// Run(), old ones restored afterwards; with on_signal, only when it says so:
/// an application may answer a signal by landing first), or when a handler throws. In all
/// cases but the duration the safe_state callback runs before Run() returns
/// (or rethrows the handler's exception).
///
/// The loop does not allocate: the engine's buffers are sized at construction,
/// and jitter is kept in fixed-size histograms (LatencyHistogram).

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "spinner/diagrams/async_updates.h"
#include "spinner/diagrams/event_engine.h"
#include "spinner/diagrams/latency_histogram.h"
#include "spinner/systems/framework/context.h"
#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/framework/system.h"

namespace spinner::systems {

/// The event counts (EventCounts: event times, periodic updates and publishes, per-step
/// publishes, initialization events) and what only the executor counts.
struct RealtimeStats : EventCounts {
  long long message_events = 0;         ///< message-triggered handler runs
  /// An event time started after the next occurrence of one of its events
  /// was already due (counted once per event).
  long long deadline_misses = 0;
  /// A handler ran longer than its event's period.
  long long overruns = 0;
  /// Occurrences not run because of MissPolicy::kSkipToNext.
  long long skipped_events = 0;
  double max_handler_duration = 0.0;    ///< seconds, any single handler call
  /// Actual start minus nominal deadline, one sample per event time.
  LatencySummary lateness;
  /// Notify() to the start of the message handler.
  LatencySummary message_latency;
  /// One entry per execution group (async_updates.h): triggers, skipped, published, late,
  /// trigger-to-publish latency and compute time on the wall clock, the thread's scheduling.
  std::vector<AsyncGroupStats> groups;
};

/// What Run() could get of the real-time environment.
struct RealtimeEnvironment {
  bool sched_fifo = false;     ///< the loop thread runs SCHED_FIFO
  bool memory_locked = false;  ///< mlockall(MCL_CURRENT | MCL_FUTURE) succeeded
  /// Human-readable, e.g. "SCHED_FIFO 80; memory locked" or
  /// "SCHED_OTHER (SCHED_FIFO not permitted: Operation not permitted); ...".
  std::string description;
};

enum class StopReason {
  kNotStopped,     ///< Run() has not returned yet
  kDuration,       ///< the configured duration elapsed (safe_state not called)
  kStopRequested,  ///< Stop() was called
  kSignal,         ///< SIGINT or SIGTERM (see stop_signal())
  kException,      ///< a handler threw; Run() rethrew it
};
const char* to_string(StopReason reason);

/// What to do when an event is so late that later occurrences are due.
enum class MissPolicy {
  kSkipToNext,  ///< run it once (late), then skip to the first occurrence not yet due
  kRunAll,      ///< run every occurrence, back to back, until caught up
};

struct RealtimeExecutorOptions {
  /// Nominal seconds to run (from the context's time at Run()); ignored
  /// when run_until_stopped is true.
  double duration = 1.0;
  bool run_until_stopped = false;
  /// Try SCHED_FIFO at this priority for the thread that calls Run().
  bool try_realtime_priority = true;
  int realtime_priority = 80;
  /// Try mlockall(MCL_CURRENT | MCL_FUTURE).
  bool lock_memory = true;
  /// Install SIGINT/SIGTERM handlers during Run().
  bool handle_signals = true;
  /// With handle_signals: called on the loop thread (between events, with the root context)
  /// for each SIGINT or SIGTERM received, with its number. true stops the run (kSignal, then
  /// the safe state); false runs on -- the application reacts in its own blocks (spinner-fly
  /// starts its landing, and stops on a second signal). Null: every signal stops. If it throws,
  /// the run stops as when a handler throws.
  std::function<bool(const Context&, int signo)> on_signal;
  MissPolicy miss_policy = MissPolicy::kSkipToNext;
  /// Commands the safe state (motors stopped, a controlled descent). Called
  /// on the loop thread with the root context after the loop stopped for any
  /// reason except the duration. If it throws while a handler's exception is
  /// being propagated, the handler's exception wins.
  std::function<void(const Context&, StopReason)> safe_state;
};

class RealtimeExecutor {
 public:
  /// A message-triggered handler: may change the root context (fix an input,
  /// set state) directly. Runs on the loop thread.
  using MessageHandler = std::function<void(Context& root_context)>;
  static constexpr int kMaxMessageEvents = 64;

  /// `system` must outlive the executor. Throws std::invalid_argument naming
  /// the leaf if any leaf has continuous state or witness functions.
  explicit RealtimeExecutor(const System& system, RealtimeExecutorOptions options = {},
                            std::unique_ptr<Context> context = nullptr);
  ~RealtimeExecutor();
  RealtimeExecutor(const RealtimeExecutor&) = delete;
  RealtimeExecutor& operator=(const RealtimeExecutor&) = delete;

  /// Registers a message event; returns the id to pass to Notify(). Not
  /// while Run() is running.
  int AddMessageHandler(MessageHandler handler);
  /// A message event that is an unrestricted update of `leaf` (a leaf of the
  /// system): computed from the current state, then committed.
  int AddMessageUpdate(const LeafSystem& leaf, UnrestrictedUpdateHandler handler);

  /// Thread-safe and async-signal-safe: marks message event `id` pending and
  /// wakes the loop. Notifications of the same id before it runs coalesce.
  void Notify(int id);
  /// Thread-safe: stops the loop after the current event (reason
  /// kStopRequested). A Stop() before Run() makes the next Run() return at
  /// once; the request is consumed when Run() returns.
  void Stop();

  /// Runs until the duration elapses or the loop is stopped; returns why. If a
  /// handler throws, calls safe_state and rethrows. Call from the thread that
  /// should get SCHED_FIFO; only one executor may run at a time.
  StopReason Run();

  /// Valid after (not during) Run().
  const RealtimeStats& Stats() const { return stats_; }
  const RealtimeEnvironment& environment() const { return environment_; }
  StopReason stop_reason() const { return stop_reason_; }
  /// The signal number when stop_reason() is kSignal.
  int stop_signal() const { return stop_signal_; }

  const System& get_system() const { return system_; }
  const Context& get_context() const { return *context_; }
  Context& get_mutable_context() { return *context_; }
  const RealtimeExecutorOptions& options() const { return options_; }

 private:
  struct Message {
    MessageHandler handler;            // or:
    int leaf = -1;                     // an unrestricted update of this leaf
    UnrestrictedUpdateHandler update;
  };
  class RunGuard;
  /// Times every handler the event engine runs.
  class Timer final : public EventEngine::HandlerTimer {
   public:
    explicit Timer(RealtimeExecutor* executor) : executor_(executor) {}
    void HandlerStarted() override;
    void HandlerFinished(double period) override;

   private:
    RealtimeExecutor* executor_;
    std::int64_t start_ns_ = 0;
  };

  std::int64_t WallOf(double t) const;  // nominal time -> CLOCK_MONOTONIC ns
  void WaitUntil(std::int64_t deadline_ns);
  void HandleDueEvents(double t);
  void RunPendingMessages();
  void TimeHandler(std::int64_t start_ns, double period);
  void Finish(StopReason reason);

  const System& system_;
  RealtimeExecutorOptions options_;
  std::unique_ptr<Context> context_;
  EventEngine events_;
  Timer timer_;
  std::vector<Message> messages_;
  std::array<std::atomic<std::int64_t>, kMaxMessageEvents> notify_time_ns_{};
  std::atomic<std::uint64_t> pending_{0};
  std::atomic<bool> stop_requested_{false};
  std::atomic<bool> running_{false};
  std::unique_ptr<AsyncUpdates> async_;
  std::atomic<bool> async_done_{false};
  int event_fd_ = -1;
  int timer_fd_ = -1;
  bool initialized_ = false;
  double t_start_ = 0.0;
  double t_end_ = 0.0;
  std::int64_t wall_start_ns_ = 0;
  RealtimeStats stats_;
  LatencyHistogram lateness_;
  LatencyHistogram message_latency_;
  RealtimeEnvironment environment_;
  StopReason stop_reason_ = StopReason::kNotStopped;
  int stop_signal_ = 0;
};

/// For a message handler: runs one leaf's discrete update `update(context, &next)` now, from
/// the leaf's current state, and commits it (the leaf's outputs then see the new state) --
/// e.g. a source block's poll followed by the controller that consumes it, in one handler.
template <class Update>
void RunDiscreteUpdateNow(Context* leaf_context, Update&& update) {
  DiscreteValues& next = leaf_context->discrete_update_buffer();
  next.SetFrom(leaf_context->get_discrete_state());
  update(*leaf_context, &next);
  leaf_context->get_mutable_discrete_state().Swap(&next);
}

}  // namespace spinner::systems
