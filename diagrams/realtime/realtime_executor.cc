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

namespace spinner::systems {
namespace {

/// Two event times closer than this are the same time (as in the Simulator).
double TimeTolerance(double t) { return 1e-12 * std::max(1.0, std::abs(t)); }

std::int64_t NowNs() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1000000000LL + ts.tv_nsec;
}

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

// --- LatencyHistogram ---------------------------------------------------------

void LatencyHistogram::Record(double seconds) {
  if (!(seconds >= 0.0)) seconds = 0.0;  // early (or NaN): the zero bin
  const double b = seconds / kBinWidth;
  const int bin = b >= kBins ? kBins : static_cast<int>(b);
  ++bins_[static_cast<size_t>(bin)];
  ++count_;
  sum_ += seconds;
  max_ = std::max(max_, seconds);
}

void LatencyHistogram::Clear() {
  bins_.fill(0);
  count_ = 0;
  max_ = 0.0;
  sum_ = 0.0;
}

double LatencyHistogram::Quantile(double q) const {
  if (count_ == 0) return 0.0;
  q = std::clamp(q, 0.0, 1.0);
  const long long rank = std::max(1LL, static_cast<long long>(std::ceil(q * static_cast<double>(count_))));
  long long seen = 0;
  for (int i = 0; i <= kBins; ++i) {
    seen += bins_[static_cast<size_t>(i)];
    if (seen >= rank) {
      if (i == kBins) return max_;
      return std::min(max_, (i + 1) * kBinWidth);
    }
  }
  return max_;
}

namespace {
LatencySummary Summarize(const LatencyHistogram& h) {
  LatencySummary s;
  s.count = h.count();
  s.p50 = h.Quantile(0.50);
  s.p99 = h.Quantile(0.99);
  s.max = h.max();
  s.mean = h.mean();
  return s;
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
      context_(context ? std::move(context) : system.CreateDefaultContext()) {
  system_.ValidateContext(*context_);
  if (!context_->is_root()) {
    throw std::invalid_argument("RealtimeExecutor: the context of '" + system.GetPathName() +
                                "' is a subcontext; run the root diagram's context");
  }
  if (!options_.run_until_stopped && !(options_.duration >= 0.0 && std::isfinite(options_.duration))) {
    throw std::invalid_argument("RealtimeExecutor: the duration must be finite and >= 0 (or set "
                                "run_until_stopped)");
  }
  std::vector<Context*> contexts;
  context_->AppendLeafContexts(&contexts);
  for (Context* c : contexts) {
    const auto* leaf = dynamic_cast<const LeafSystem*>(&c->get_system());
    if (leaf == nullptr) {
      throw std::invalid_argument("RealtimeExecutor: system '" + c->get_system().GetPathName() +
                                  "' is neither a LeafSystem nor a Diagram");
    }
    if (c->num_continuous_states() > 0) {
      throw std::invalid_argument(
          "RealtimeExecutor: system '" + leaf->GetPathName() + "' has " +
          std::to_string(c->num_continuous_states()) +
          " continuous state(s); a real-time executor has nothing to integrate them with. "
          "Replace it with a discrete-time block (or the hardware it models)");
    }
    if (!leaf->witness_functions().empty()) {
      throw std::invalid_argument("RealtimeExecutor: system '" + leaf->GetPathName() +
                                  "' declares witness functions, which need an integrator");
    }
    leaves_.push_back({leaf, c});
  }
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
  int index = -1;
  for (size_t i = 0; i < leaves_.size(); ++i) {
    if (leaves_[i].system == &leaf) index = static_cast<int>(i);
  }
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
  notify_time_ns_[static_cast<size_t>(id)].compare_exchange_strong(expected, NowNs());
  pending_.fetch_or(std::uint64_t{1} << id);
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = write(event_fd_, &one, sizeof one);
}

void RealtimeExecutor::Stop() {
  stop_requested_ = true;
  const std::uint64_t one = 1;
  [[maybe_unused]] const ssize_t n = write(event_fd_, &one, sizeof one);
}

void RealtimeExecutor::CheckInputs() const {
  for (int i = 0; i < system_.num_input_ports(); ++i) {
    const InputPort& port = system_.get_input_port(i);
    if (!port.HasValue(*context_)) {
      throw std::logic_error("RealtimeExecutor::Run: " + port.GetDescription() +
                             " has no value; fix it with FixValue before running");
    }
  }
  for (const Leaf& leaf : leaves_) {
    for (int i = 0; i < leaf.system->num_input_ports(); ++i) {
      const InputPort& port = leaf.system->get_input_port(i);
      const InputSlot& slot = port.ResolveSlot(*leaf.context);
      if (slot.fixed == nullptr && slot.source_port == nullptr) {
        throw std::logic_error("RealtimeExecutor::Run: " + port.GetDescription() +
                               " has no value (neither connected nor fixed)");
      }
    }
  }
}

void RealtimeExecutor::Schedule(double t0) {
  scheduled_.clear();
  const double tol = TimeTolerance(t0);
  for (size_t i = 0; i < leaves_.size(); ++i) {
    for (const PeriodicEvent& e : leaves_[i].system->periodic_events()) {
      long long k = std::max(0LL, static_cast<long long>(std::ceil((t0 - e.offset) / e.period)));
      while (k > 0 && e.time_of(k - 1) >= t0 - tol) --k;
      while (e.time_of(k) < t0 - tol) ++k;
      scheduled_.push_back({&e, static_cast<int>(i), k, e.time_of(k)});
    }
  }
}

std::int64_t RealtimeExecutor::WallOf(double t) const {
  return wall_start_ns_ + static_cast<std::int64_t>(std::llround((t - t_start_) * 1e9));
}

void RealtimeExecutor::WaitUntil(std::int64_t deadline_ns) {
  const bool use_poll = !messages_.empty() || deadline_ns == std::numeric_limits<std::int64_t>::max();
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
  const double d = static_cast<double>(NowNs() - start_ns) * 1e-9;
  stats_.max_handler_duration = std::max(stats_.max_handler_duration, d);
  if (d > period) ++stats_.overruns;
}

void RealtimeExecutor::RunUnrestrictedFor(int leaf_index, const UnrestrictedUpdateHandler* const* handlers,
                                          int n, double period, bool commit) {
  // Compute the leaf's next state from its current one (into its update
  // buffers); commit only if asked (the caller commits all leaves together).
  Context& c = *leaves_[static_cast<size_t>(leaf_index)].context;
  const ContinuousState& x = c.get_continuous_state();
  Eigen::VectorXd& xc_next = c.continuous_update_buffer();
  xc_next = x.get_vector();
  c.discrete_update_buffer().SetFrom(c.get_discrete_state());
  c.abstract_update_buffer().SetFrom(c.abstract_storage());
  ContinuousState xc_view(xc_next.data(), x.num_q(), x.num_v(), x.num_z());
  State next(&xc_view, &c.discrete_update_buffer(), &c.abstract_update_buffer());
  for (int j = 0; j < n; ++j) {
    const std::int64_t t0 = NowNs();
    (*handlers[j])(c, &next);
    TimeHandler(t0, period);
  }
  if (commit) {
    c.get_mutable_discrete_state().Swap(&c.discrete_update_buffer());
    c.abstract_storage().Swap(&c.abstract_update_buffer());
  }
}

void RealtimeExecutor::HandleDueEvents(double t) {
  const std::int64_t start = NowNs();
  const double horizon = t + TimeTolerance(t);
  due_.clear();
  for (Scheduled& s : scheduled_) {
    if (s.time <= horizon) due_.push_back(&s);
  }
  if (due_.empty()) return;
  lateness_.Record(static_cast<double>(start - WallOf(t)) * 1e-9);
  for (Scheduled* s : due_) {
    if (start > WallOf(s->event->time_of(s->k + 1))) ++stats_.deadline_misses;
  }
  context_->SetTime(t);
  ++stats_.event_times;

  // Unrestricted updates: compute every leaf's next state, then commit all.
  // due_ is in leaf order (scheduled_ is).
  int computed_first = -1, computed_last = -1;
  for (size_t i = 0; i < due_.size();) {
    if (due_[i]->event->kind != EventKind::kUnrestrictedUpdate) {
      ++i;
      continue;
    }
    const int leaf = due_[i]->leaf;
    handlers_.clear();
    double period = std::numeric_limits<double>::infinity();
    size_t j = i;
    for (; j < due_.size() && due_[j]->leaf == leaf; ++j) {
      if (due_[j]->event->kind != EventKind::kUnrestrictedUpdate) continue;
      handlers_.push_back(&due_[j]->event->unrestricted);
      period = std::min(period, due_[j]->event->period);
    }
    RunUnrestrictedFor(leaf, handlers_.data(), static_cast<int>(handlers_.size()), period, false);
    stats_.unrestricted_updates += static_cast<long long>(handlers_.size());
    if (computed_first < 0) computed_first = static_cast<int>(i);
    computed_last = static_cast<int>(j);
    i = j;
  }
  if (computed_first >= 0) {
    int last = -1;
    for (int i = computed_first; i < computed_last; ++i) {
      const Scheduled* s = due_[static_cast<size_t>(i)];
      if (s->event->kind != EventKind::kUnrestrictedUpdate || s->leaf == last) continue;
      last = s->leaf;
      Context& c = *leaves_[static_cast<size_t>(s->leaf)].context;
      c.get_mutable_discrete_state().Swap(&c.discrete_update_buffer());
      c.abstract_storage().Swap(&c.abstract_update_buffer());
    }
  }

  // Discrete updates: same, into the discrete update buffers.
  bool any_discrete = false;
  for (size_t i = 0; i < due_.size();) {
    if (due_[i]->event->kind != EventKind::kDiscreteUpdate) {
      ++i;
      continue;
    }
    any_discrete = true;
    const int leaf = due_[i]->leaf;
    Context& c = *leaves_[static_cast<size_t>(leaf)].context;
    DiscreteValues& next = c.discrete_update_buffer();
    next.SetFrom(c.get_discrete_state());
    size_t j = i;
    for (; j < due_.size() && due_[j]->leaf == leaf; ++j) {
      if (due_[j]->event->kind != EventKind::kDiscreteUpdate) continue;
      const std::int64_t t0 = NowNs();
      due_[j]->event->discrete(c, &next);
      TimeHandler(t0, due_[j]->event->period);
      ++stats_.discrete_updates;
    }
    i = j;
  }
  if (any_discrete) {
    int last = -1;
    for (Scheduled* s : due_) {
      if (s->event->kind != EventKind::kDiscreteUpdate || s->leaf == last) continue;
      last = s->leaf;
      Context& c = *leaves_[static_cast<size_t>(s->leaf)].context;
      c.get_mutable_discrete_state().Swap(&c.discrete_update_buffer());
    }
  }

  // Publishes see the updated state.
  for (Scheduled* s : due_) {
    if (s->event->kind != EventKind::kPublish) continue;
    const std::int64_t t0 = NowNs();
    s->event->publish(*leaves_[static_cast<size_t>(s->leaf)].context);
    TimeHandler(t0, s->event->period);
    ++stats_.publishes;
  }
  for (const auto& [handler, c] : per_step_) {
    (*handler)(*c);
    ++stats_.per_step_publishes;
  }

  // Next occurrences.
  const std::int64_t now = NowNs();
  for (Scheduled* s : due_) {
    ++s->k;
    if (options_.miss_policy == MissPolicy::kSkipToNext) {
      while (WallOf(s->event->time_of(s->k)) < now) {
        const double ts = s->event->time_of(s->k);
        if (!std::isfinite(t_end_) || ts < t_end_ - TimeTolerance(t_end_)) ++stats_.skipped_events;
        ++s->k;
      }
    }
    s->time = s->event->time_of(s->k);
  }
}

void RealtimeExecutor::RunPendingMessages() {
  std::uint64_t pending = pending_.exchange(0);
  while (pending != 0) {
    const int id = __builtin_ctzll(pending);
    pending &= pending - 1;
    if (static_cast<size_t>(id) >= messages_.size()) continue;
    const std::int64_t start = NowNs();
    const std::int64_t notified = notify_time_ns_[static_cast<size_t>(id)].exchange(0);
    if (notified != 0) message_latency_.Record(static_cast<double>(start - notified) * 1e-9);
    const double elapsed = t_start_ + static_cast<double>(start - wall_start_ns_) * 1e-9;
    if (elapsed > context_->get_time()) context_->SetTime(elapsed);
    Message& m = messages_[static_cast<size_t>(id)];
    if (m.handler) {
      m.handler(*context_);
      TimeHandler(start, std::numeric_limits<double>::infinity());
    } else {
      const UnrestrictedUpdateHandler* h = &m.update;
      RunUnrestrictedFor(m.leaf, &h, 1, std::numeric_limits<double>::infinity(), true);
    }
    ++stats_.message_events;
  }
}

void RealtimeExecutor::Finish(StopReason reason) {
  stop_reason_ = reason;
  stats_.lateness = Summarize(lateness_);
  stats_.message_latency = Summarize(message_latency_);
}

StopReason RealtimeExecutor::Run() {
  CheckInputs();
  stats_ = RealtimeStats{};
  lateness_.Clear();
  message_latency_.Clear();
  stop_reason_ = StopReason::kNotStopped;
  stop_signal_ = 0;
  // Preallocate everything the loop uses.
  per_step_.clear();
  for (const Leaf& leaf : leaves_) {
    for (const PublishHandler& h : leaf.system->per_step_publish_events()) per_step_.emplace_back(&h, leaf.context);
  }
  size_t max_events = 0;
  for (const Leaf& leaf : leaves_) {
    max_events += leaf.system->periodic_events().size() + leaf.system->initialization_events().size();
  }
  due_.reserve(max_events);
  handlers_.reserve(max_events + 1);

  RunGuard guard(this);
  struct ConsumeStop {
    std::atomic<bool>* flag;
    ~ConsumeStop() { *flag = false; }
  } consume_stop{&stop_requested_};
  try {
    if (!initialized_) {
      // Initialization events: simultaneous unrestricted updates at t_start.
      for (size_t i = 0; i < leaves_.size(); ++i) {
        const auto& init = leaves_[i].system->initialization_events();
        if (init.empty()) continue;
        handlers_.clear();
        for (const UnrestrictedUpdateHandler& h : init) handlers_.push_back(&h);
        RunUnrestrictedFor(static_cast<int>(i), handlers_.data(), static_cast<int>(handlers_.size()),
                           std::numeric_limits<double>::infinity(), false);
        stats_.initialization_events += static_cast<long long>(handlers_.size());
      }
      for (size_t i = 0; i < leaves_.size(); ++i) {
        if (leaves_[i].system->initialization_events().empty()) continue;
        Context& c = *leaves_[i].context;
        c.get_mutable_discrete_state().Swap(&c.discrete_update_buffer());
        c.abstract_storage().Swap(&c.abstract_update_buffer());
      }
      initialized_ = true;
    }
    t_start_ = context_->get_time();
    t_end_ = options_.run_until_stopped ? std::numeric_limits<double>::infinity()
                                        : t_start_ + options_.duration;
    const double t_end = t_end_;
    Schedule(t_start_);
    wall_start_ns_ = NowNs();
    for (;;) {
      if (options_.handle_signals && g_signal_received.load() != 0) {
        stop_signal_ = g_signal_received.load();
        Finish(StopReason::kSignal);
        break;
      }
      if (stop_requested_) {
        Finish(StopReason::kStopRequested);
        break;
      }
      if (pending_.load(std::memory_order_relaxed) != 0) {
        RunPendingMessages();
        continue;  // re-check stops
      }
      double t_next = std::numeric_limits<double>::infinity();
      for (const Scheduled& s : scheduled_) t_next = std::min(t_next, s.time);
      if (!options_.run_until_stopped && t_next >= t_end - TimeTolerance(t_end)) {
        // No periodic event left before the end: wait for messages until then.
        const std::int64_t end_ns = WallOf(t_end);
        if (NowNs() >= end_ns) {
          Finish(StopReason::kDuration);
          break;
        }
        WaitUntil(end_ns);
        continue;
      }
      const std::int64_t deadline =
          std::isfinite(t_next) ? WallOf(t_next) : std::numeric_limits<std::int64_t>::max();
      if (NowNs() < deadline) {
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
    throw;
  }
  if (stop_reason_ != StopReason::kDuration && options_.safe_state) {
    options_.safe_state(*context_, stop_reason_);
  }
  return stop_reason_;
}

}  // namespace spinner::systems
