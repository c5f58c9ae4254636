#include "spinner/diagrams/realtime/realtime_executor.h"

#include <pthread.h>
#include <sched.h>
#include <sys/eventfd.h>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/timerfd.h>
#include <poll.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "spinner/diagrams/monotonic_clock.h"

namespace spinner::systems {
namespace {

timespec ToTimespec(std::int64_t ns) {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(ns / 1000000000LL);
  ts.tv_nsec = static_cast<long>(ns % 1000000000LL);
  return ts;
}

// --- Signals: one running executor at a time owns them. ---------------------
std::atomic<int> g_signal_wake_fd{-1};
std::atomic<int> g_signal_received{0};  // lock-free: async-signal-safe
static_assert(std::atomic<int>::is_always_lock_free);
std::atomic<bool> g_executor_running{false};

extern "C" void SpinnerRealtimeSignalHandler(int signo) {
  g_signal_received = signo;
  const int fd = g_signal_wake_fd.load();
  if (fd >= 0) {
    const std::uint64_t one = 1;
    const int saved = errno;
    [[maybe_unused]] const ssize_t n = write(fd, &one, sizeof one);
    errno = saved;
  }
}

}  // namespace

const char* to_string(StopReason reason) {
  switch (reason) {
    case StopReason::kNotStopped: return "not stopped";
    case StopReason::kDuration: return "duration elapsed";
    case StopReason::kStopRequested: return "stop requested";
    case StopReason::kSignal: return "signal";
    case StopReason::kException: return "exception";
  }
  return "?";
}

// --- Run-time environment: signals, scheduling, memory; undone on exit. -------

class RealtimeExecutor::RunGuard {
 public:
  explicit RunGuard(RealtimeExecutor* ex) : ex_(ex) {
    bool expected = false;
    if (!g_executor_running.compare_exchange_strong(expected, true)) {
      throw std::logic_error("RealtimeExecutor::Run: another RealtimeExecutor is running");
    }
    ex_->running_ = true;
    std::ostringstream desc;
    RealtimeEnvironment& env = ex_->environment_;
    env = RealtimeEnvironment{};
    if (ex_->options_.try_realtime_priority) {
      pthread_getschedparam(pthread_self(), &old_policy_, &old_param_);
      sched_param p{};
      p.sched_priority = std::clamp(ex_->options_.realtime_priority, sched_get_priority_min(SCHED_FIFO),
                                    sched_get_priority_max(SCHED_FIFO));
      const int rc = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
      if (rc == 0) {
        env.sched_fifo = true;
        restore_sched_ = true;
        desc << "SCHED_FIFO " << p.sched_priority;
      } else {
        desc << "SCHED_OTHER (SCHED_FIFO not permitted: " << std::strerror(rc) << ")";
      }
    } else {
      desc << "SCHED_OTHER (SCHED_FIFO not requested)";
    }
    desc << "; ";
    if (ex_->options_.lock_memory) {
      if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
        env.memory_locked = true;
        unlock_ = true;
        desc << "memory locked";
      } else {
        desc << "memory not locked (mlockall: " << std::strerror(errno) << ")";
      }
    } else {
      desc << "memory not locked (not requested)";
    }
    // A SCHED_OTHER thread's sleeps may end up to 50 us late by default
    // (timer slack); ask for the least (ignored for SCHED_FIFO anyway).
    old_slack_ = prctl(PR_GET_TIMERSLACK, 0, 0, 0, 0);
    if (old_slack_ > 1) prctl(PR_SET_TIMERSLACK, 1UL, 0, 0, 0);
    env.description = desc.str();
    if (ex_->options_.handle_signals) {
      g_signal_received = 0;
      g_signal_wake_fd = ex_->event_fd_;
      struct sigaction sa {};
      sa.sa_handler = SpinnerRealtimeSignalHandler;
      sigemptyset(&sa.sa_mask);
      sa.sa_flags = 0;  // no SA_RESTART: waits return EINTR
      sigaction(SIGINT, &sa, &old_int_);
      sigaction(SIGTERM, &sa, &old_term_);
      signals_ = true;
    }
  }
  ~RunGuard() {
    if (signals_) {
      sigaction(SIGINT, &old_int_, nullptr);
      sigaction(SIGTERM, &old_term_, nullptr);
      g_signal_wake_fd = -1;
    }
    if (old_slack_ > 1) prctl(PR_SET_TIMERSLACK, static_cast<unsigned long>(old_slack_), 0, 0, 0);
    if (unlock_) munlockall();
    if (restore_sched_) pthread_setschedparam(pthread_self(), old_policy_, &old_param_);
    ex_->running_ = false;
    g_executor_running = false;
  }
  RunGuard(const RunGuard&) = delete;
  RunGuard& operator=(const RunGuard&) = delete;

 private:
  RealtimeExecutor* ex_;
  bool signals_ = false, unlock_ = false, restore_sched_ = false;
  struct sigaction old_int_ {}, old_term_ {};
  int old_policy_ = SCHED_OTHER;
  int old_slack_ = -1;
  sched_param old_param_{};
};

// --- RealtimeExecutor ---------------------------------------------------------

RealtimeExecutor::RealtimeExecutor(const System& system, RealtimeExecutorOptions options,
                                   std::unique_ptr<Context> context)
    : system_(system), options_(std::move(options)),
      context_(context ? std::move(context) : system.CreateDefaultContext()),
      events_("RealtimeExecutor"), timer_(this) {
  system_.ValidateContext(*context_);
  if (!context_->is_root()) {
    throw std::invalid_argument("RealtimeExecutor: the context of '" + system.GetPathName() +
                                "' is a subcontext; run the root diagram's context");
  }
  if (!options_.run_until_stopped && !(options_.duration >= 0.0 && std::isfinite(options_.duration))) {
    throw std::invalid_argument("RealtimeExecutor: the duration must be finite and >= 0 (or set "
                                "run_until_stopped)");
  }
  events_.Bind(context_.get());
  events_.set_check_finite(false);  // values reach the hardware blocks as computed
  events_.set_handler_timer(&timer_);
  async_ = std::make_unique<AsyncUpdates>("RealtimeExecutor", AsyncUpdates::Mode::kThreaded);
  for (const EventEngine::Leaf& leaf : events_.leaves()) {
    if (leaf.context->num_continuous_states() > 0) {
      throw std::invalid_argument(
          "RealtimeExecutor: system '" + leaf.system->GetPathName() + "' has " +
          std::to_string(leaf.context->num_continuous_states()) +
          " continuous state(s); a real-time executor has nothing to integrate them with. "
          "Replace it with a discrete-time block (or the hardware it models)");
    }
    if (!leaf.system->witness_functions().empty()) {
      throw std::invalid_argument("RealtimeExecutor: system '" + leaf.system->GetPathName() +
                                  "' declares witness functions, which need an integrator");
    }
  }
  async_->Bind(&events_, context_.get());  // refuses, naming it, a block that cannot run asynchronously
  event_fd_ = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  timer_fd_ = timerfd_create(CLOCK_MONOTONIC, TFD_NONBLOCK | TFD_CLOEXEC);
  if (event_fd_ < 0 || timer_fd_ < 0) {
    const std::string err = std::strerror(errno);
    if (event_fd_ >= 0) close(event_fd_);
    if (timer_fd_ >= 0) close(timer_fd_);
    throw std::runtime_error("RealtimeExecutor: eventfd/timerfd_create failed: " + err);
  }
  for (auto& t : notify_time_ns_) t = 0;
}

RealtimeExecutor::~RealtimeExecutor() {
  close(event_fd_);
  close(timer_fd_);
}

int RealtimeExecutor::AddMessageHandler(MessageHandler handler) {
  if (running_) throw std::logic_error("RealtimeExecutor::AddMessageHandler: called during Run()");
  if (!handler) throw std::invalid_argument("RealtimeExecutor::AddMessageHandler: empty handler");
  if (messages_.size() >= kMaxMessageEvents) {
    throw std::length_error("RealtimeExecutor: at most 64 message events");
  }
  Message m;
  m.handler = std::move(handler);
  messages_.push_back(std::move(m));
  return static_cast<int>(messages_.size()) - 1;
}

int RealtimeExecutor::AddMessageUpdate(const LeafSystem& leaf, UnrestrictedUpdateHandler handler) {
  if (running_) throw std::logic_error("RealtimeExecutor::AddMessageUpdate: called during Run()");
  if (!handler) throw std::invalid_argument("RealtimeExecutor::AddMessageUpdate: empty handler");
  if (messages_.size() >= kMaxMessageEvents) {
    throw std::length_error("RealtimeExecutor: at most 64 message events");
  }
  const int index = events_.FindLeaf(leaf);
  if (index < 0) {
    throw std::invalid_argument("RealtimeExecutor::AddMessageUpdate: '" + leaf.GetPathName() +
                                "' is not a leaf of '" + system_.GetPathName() + "'");
  }
  Message m;
  m.leaf = index;
  m.update = std::move(handler);
  messages_.push_back(std::move(m));
  return static_cast<int>(messages_.size()) - 1;
}

void RealtimeExecutor::Notify(int id) {
  if (id < 0 || id >= kMaxMessageEvents) return;  // async-signal-safe: no throw
  std::int64_t expected = 0;
  notify_time_ns_[static_cast<size_t>(id)].compare_exchange_strong(expected, MonotonicNowNs());
  pending_.fetch_or(std::uint64_t{1} << id);
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = write(event_fd_, &one, sizeof one);
}

void RealtimeExecutor::Stop() {
  stop_requested_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = write(event_fd_, &one, sizeof one);
}

std::int64_t RealtimeExecutor::WallOf(double t) const {
  return wall_start_ns_ + static_cast<std::int64_t>(std::llround((t - t_start_) * 1e9));
}

void RealtimeExecutor::WaitUntil(std::int64_t deadline_ns) {
  const bool use_poll =
      !messages_.empty() || !async_->empty() || deadline_ns == std::numeric_limits<std::int64_t>::max();
  if (!use_poll) {
    // Pure periodic: the plain absolute sleep. A signal interrupts it (EINTR);
    // Stop() from another thread is seen at the next deadline at the latest.
    const timespec ts = ToTimespec(deadline_ns);
    clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr);
    return;
  }
  itimerspec spec{};
  if (deadline_ns != std::numeric_limits<std::int64_t>::max()) {
    spec.it_value = ToTimespec(std::max<std::int64_t>(deadline_ns, 1));
  }  // else: disarmed, wait for the eventfd only
  timerfd_settime(timer_fd_, TFD_TIMER_ABSTIME, &spec, nullptr);
  pollfd fds[2] = {{timer_fd_, POLLIN, 0}, {event_fd_, POLLIN, 0}};
  const int rc = poll(fds, 2, -1);
  if (rc > 0) {
    std::uint64_t v = 0;
    if (fds[0].revents & POLLIN) {
      [[maybe_unused]] const ssize_t n = read(timer_fd_, &v, sizeof v);
    }
    if (fds[1].revents & POLLIN) {
      [[maybe_unused]] const ssize_t n = read(event_fd_, &v, sizeof v);
    }
  }
}

void RealtimeExecutor::TimeHandler(std::int64_t start_ns, double period) {
  const double d = static_cast<double>(MonotonicNowNs() - start_ns) * 1e-9;
  stats_.max_handler_duration = std::max(stats_.max_handler_duration, d);
  if (d > period) ++stats_.overruns;
}

void RealtimeExecutor::Timer::HandlerStarted() { start_ns_ = MonotonicNowNs(); }

void RealtimeExecutor::Timer::HandlerFinished(double period) { executor_->TimeHandler(start_ns_, period); }

void RealtimeExecutor::HandleDueEvents(double t) {
  const std::int64_t start = MonotonicNowNs();
  if (!events_.CollectDue(t)) return;
  lateness_.Record(static_cast<double>(start - WallOf(t)) * 1e-9);
  for (const EventEngine::ScheduledEvent* s : events_.due()) {
    if (start > WallOf(s->event->time_of(s->k + 1))) ++stats_.deadline_misses;
  }
  context_->SetTime(t);
  async_->TriggerDue(events_.due(), t);  // inputs read now, before this time's updates commit
  events_.DispatchDue(&stats_);
  events_.RunPerStepPublishes(&stats_);

  // Next occurrences; with kSkipToNext, none that is already late.
  const std::int64_t now = MonotonicNowNs();
  events_.AdvanceDue();
  if (options_.miss_policy != MissPolicy::kSkipToNext) return;
  for (EventEngine::ScheduledEvent* s : events_.due()) {
    while (WallOf(s->time) < now) {
      if (!std::isfinite(t_end_) || s->time < t_end_ - EventTimeTolerance(t_end_)) ++stats_.skipped_events;
      s->Advance();
    }
  }
}

void RealtimeExecutor::RunPendingMessages() {
  std::uint64_t pending = pending_.exchange(0);
  while (pending != 0) {
    const int id = __builtin_ctzll(pending);
    pending &= pending - 1;
    if (static_cast<size_t>(id) >= messages_.size()) continue;
    const std::int64_t start = MonotonicNowNs();
    const std::int64_t notified = notify_time_ns_[static_cast<size_t>(id)].exchange(0);
    if (notified != 0) message_latency_.Record(static_cast<double>(start - notified) * 1e-9);
    const double elapsed = t_start_ + static_cast<double>(start - wall_start_ns_) * 1e-9;
    if (elapsed > context_->get_time()) context_->SetTime(elapsed);
    Message& m = messages_[static_cast<size_t>(id)];
    if (m.handler) {
      m.handler(*context_);
      TimeHandler(start, std::numeric_limits<double>::infinity());
    } else {
      const EventEngine::UpdateCall call{m.leaf, &m.update, std::numeric_limits<double>::infinity()};
      events_.RunUnrestricted(&call, 1, nullptr);
    }
    ++stats_.message_events;
  }
}

void RealtimeExecutor::Finish(StopReason reason) {
  stop_reason_ = reason;
  stats_.lateness = lateness_.Summarize();
  stats_.message_latency = message_latency_.Summarize();
}

StopReason RealtimeExecutor::Run() {
  events_.CheckInputs("RealtimeExecutor::Run", "running");
  stats_ = RealtimeStats{};
  lateness_.Clear();
  message_latency_.Clear();
  stop_reason_ = StopReason::kNotStopped;
  stop_signal_ = 0;

  RunGuard guard(this);
  struct ConsumeStop {
    std::atomic<bool>* flag;
    ~ConsumeStop() { *flag = false; }
  } consume_stop{&stop_requested_};
  try {
    if (!initialized_) {
      // Initialization events: simultaneous unrestricted updates at t_start.
      events_.RunInitializationEvents(&stats_);
      initialized_ = true;
    }
    t_start_ = context_->get_time();
    t_end_ = options_.run_until_stopped ? std::numeric_limits<double>::infinity()
                                        : t_start_ + options_.duration;
    const double t_end = t_end_;
    events_.Schedule(t_start_);
    async_done_ = false;
    async_->Start([this] {
      async_done_.store(true, std::memory_order_release);
      const std::uint64_t one = 1;
      [[maybe_unused]] const ssize_t n = write(event_fd_, &one, sizeof one);
    }, environment_.sched_fifo ? options_.realtime_priority : 0);
    wall_start_ns_ = MonotonicNowNs();
    for (;;) {
      if (async_done_.load(std::memory_order_acquire)) {
        async_done_.store(false);
        async_->PublishDue(0.0);
      }
      if (options_.handle_signals && g_signal_received.load() != 0) {
        const int signo = g_signal_received.exchange(0);
        if (!options_.on_signal || options_.on_signal(*context_, signo)) {
          stop_signal_ = signo;
          Finish(StopReason::kSignal);
          break;
        }
        continue;  // the application answers it; re-check the other stops
      }
      if (stop_requested_) {
        Finish(StopReason::kStopRequested);
        break;
      }
      if (pending_.load(std::memory_order_relaxed) != 0) {
        RunPendingMessages();
        continue;  // re-check stops
      }
      const double t_next = events_.NextEventTime();
      if (!options_.run_until_stopped && t_next >= t_end - EventTimeTolerance(t_end)) {
        // No periodic event left before the end: wait for messages until then.
        const std::int64_t end_ns = WallOf(t_end);
        if (MonotonicNowNs() >= end_ns) {
          Finish(StopReason::kDuration);
          break;
        }
        WaitUntil(end_ns);
        continue;
      }
      const std::int64_t deadline =
          std::isfinite(t_next) ? WallOf(t_next) : std::numeric_limits<std::int64_t>::max();
      if (MonotonicNowNs() < deadline) {
        WaitUntil(deadline);
        continue;  // woken by the deadline, a message, a signal or Stop()
      }
      HandleDueEvents(t_next);
    }
  } catch (...) {
    Finish(StopReason::kException);
    if (options_.safe_state) {
      try {
        options_.safe_state(*context_, StopReason::kException);
      } catch (...) {
        // The handler's exception is the one to report.
      }
    }
    try {
      async_->Stop();
    } catch (...) {  // the first exception is the one to report
    }
    stats_.groups = async_->Stats();
    throw;
  }
  if (stop_reason_ != StopReason::kDuration && options_.safe_state) {
    try {
      options_.safe_state(*context_, stop_reason_);
    } catch (...) {
      async_->Stop();
      throw;
    }
  }
  async_->Stop();  // joins the workers; publishes what they finished (rethrows their failure)
  stats_.groups = async_->Stats();
  return stop_reason_;
}

}  // namespace spinner::systems
