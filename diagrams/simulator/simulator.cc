#include "spinner/diagrams/simulator/simulator.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"

namespace spinner::systems {
namespace {

/// Two event times closer than this are the same time.
double TimeTolerance(double t) { return 1e-12 * std::max(1.0, std::abs(t)); }

std::string FormatTime(double t) {
  std::ostringstream os;
  os.precision(17);
  os << t;
  return os.str();
}

}  // namespace

/// The leaves' witness functions, as the integrator sees them.
class Simulator::Witnesses final : public WitnessSet {
 public:
  struct Entry {
    const WitnessFunction* witness;
    int leaf;
    const Context* context;
  };
  std::vector<Entry> entries;
  int size() const override { return static_cast<int>(entries.size()); }
  void Eval(const Context&, double* g) const override {
    for (size_t i = 0; i < entries.size(); ++i) {
      g[i] = entries[i].witness->calc(*entries[i].context);
    }
  }
  bool Triggers(int i, double g0, double g1) const override {
    return entries[static_cast<size_t>(i)].witness->Triggers(g0, g1);
  }
  int direction(int i) const override {
    switch (entries[static_cast<size_t>(i)].witness->direction) {
      case WitnessDirection::kRising: return 1;
      case WitnessDirection::kFalling: return -1;
      case WitnessDirection::kBoth: return 0;
    }
    return 0;
  }
};

Simulator::Simulator(const System& system, std::unique_ptr<Context> context)
    : system_(system), context_(context ? std::move(context) : system.CreateDefaultContext()),
      integrator_(std::make_unique<RungeKutta4Integrator>(1e-3)),
      witnesses_(std::make_unique<Witnesses>()) {
  system_.ValidateContext(*context_);
  if (!context_->is_root()) {
    throw std::logic_error("Simulator: the context of '" + system.GetPathName() +
                           "' is a subcontext; simulate the root diagram's context");
  }
}

Simulator::~Simulator() = default;

void Simulator::set_integrator(std::unique_ptr<Integrator> integrator) {
  if (integrator == nullptr) throw std::logic_error("Simulator::set_integrator: null integrator");
  integrator_ = std::move(integrator);
  initialized_ = false;
}

void Simulator::CollectLeaves() {
  leaves_.clear();
  std::vector<Context*> contexts;
  context_->AppendLeafContexts(&contexts);
  for (Context* c : contexts) {
    const auto* leaf = dynamic_cast<const LeafSystem*>(&c->get_system());
    if (leaf == nullptr) {
      throw std::logic_error("Simulator: system '" + c->get_system().GetPathName() +
                             "' is neither a LeafSystem nor a Diagram");
    }
    leaves_.push_back({leaf, c});
  }
}

void Simulator::MarkDerivativeDependencies() {
  // A leaf reaches the derivatives if it has continuous state, or if one of
  // its outputs feeds (through direct-feedthrough blocks) a leaf that does.
  // Walk backwards from the continuous leaves along the wiring.
  reaches_derivatives_.assign(leaves_.size(), false);
  auto index_of = [&](const Context* c) {
    for (size_t i = 0; i < leaves_.size(); ++i) {
      if (leaves_[i].context == c) return static_cast<int>(i);
    }
    return -1;
  };
  std::vector<int> stack;
  for (size_t i = 0; i < leaves_.size(); ++i) {
    if (leaves_[i].context->num_continuous_states() > 0) {
      reaches_derivatives_[i] = true;
      stack.push_back(static_cast<int>(i));
    }
  }
  while (!stack.empty()) {
    const Leaf& leaf = leaves_[static_cast<size_t>(stack.back())];
    stack.pop_back();
    for (int p = 0; p < leaf.system->num_input_ports(); ++p) {
      const InputSlot& slot = leaf.system->get_input_port(p).ResolveSlot(*leaf.context);
      if (slot.source_port == nullptr) continue;  // fixed: no state behind it
      const auto [port, context] = slot.source_port->ResolveToLeaf(*slot.source_context);
      const int source = index_of(context);
      if (source < 0 || reaches_derivatives_[static_cast<size_t>(source)]) continue;
      reaches_derivatives_[static_cast<size_t>(source)] = true;
      // Its inputs matter only through outputs with direct feedthrough, but
      // its state matters in any case; following all inputs is conservative.
      stack.push_back(source);
    }
  }
}

void Simulator::CheckInputs() const {
  for (int i = 0; i < system_.num_input_ports(); ++i) {
    const InputPort& port = system_.get_input_port(i);
    if (!port.HasValue(*context_)) {
      throw std::logic_error("Simulator::Initialize: " + port.GetDescription() +
                             " has no value; fix it with FixValue before simulating");
    }
  }
  for (const Leaf& leaf : leaves_) {
    for (int i = 0; i < leaf.system->num_input_ports(); ++i) {
      const InputPort& port = leaf.system->get_input_port(i);
      // ResolveSlot finds where the value should come from without evaluating.
      const InputSlot& slot = port.ResolveSlot(*leaf.context);
      if (slot.fixed == nullptr && slot.source_port == nullptr) {
        const InputPort& missing = slot.owner->get_system().get_input_port(slot.index);
        throw std::logic_error("Simulator::Initialize: " + port.GetDescription() +
                               " has no value" +
                               (&missing == &port ? std::string(": it is neither connected nor fixed")
                                                  : ": it is exported as " + missing.GetDescription() +
                                                        ", which has no value"));
      }
    }
  }
}

void Simulator::Initialize() {
  CollectLeaves();
  CheckInputs();
  MarkDerivativeDependencies();
  // Initialization events: simultaneous unrestricted updates at t0.
  calls_.clear();
  for (size_t i = 0; i < leaves_.size(); ++i) {
    for (const UnrestrictedUpdateHandler& h : leaves_[i].system->initialization_events()) {
      calls_.push_back({static_cast<int>(i), &h});
    }
  }
  if (!calls_.empty()) RunUnrestricted(calls_, &stats_.initialization_events);
  Schedule(context_->get_time());
  witnesses_->entries.clear();
  for (size_t i = 0; i < leaves_.size(); ++i) {
    for (const WitnessFunction& w : leaves_[i].system->witness_functions()) {
      witnesses_->entries.push_back({&w, static_cast<int>(i), leaves_[i].context});
    }
  }
  integrator_->set_witnesses(witnesses_->entries.empty() ? nullptr : witnesses_.get());
  integrator_->Initialize(system_, context_.get());
  per_step_.clear();
  for (const Leaf& leaf : leaves_) {
    for (const PublishHandler& h : leaf.system->per_step_publish_events()) {
      per_step_.emplace_back(&h, leaf.context);
    }
  }
  size_t max_calls = witnesses_->entries.size();
  for (const Leaf& leaf : leaves_) max_calls += leaf.system->periodic_events().size();
  due_.clear();
  due_.reserve(scheduled_.size());
  due_kind_.clear();
  due_kind_.reserve(scheduled_.size());
  calls_.clear();
  calls_.reserve(max_calls);
  initialized_ = true;
  PerStepPublish();
}

void Simulator::Schedule(double t0) {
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

double Simulator::NextEventTime() const {
  double t = std::numeric_limits<double>::infinity();
  for (const Scheduled& s : scheduled_) t = std::min(t, s.time);
  return t;
}

void Simulator::CheckDiscreteFinite(const Leaf& leaf, const DiscreteValues& values) const {
  for (int g = 0; g < values.num_groups(); ++g) {
    const Eigen::VectorXd& v = values.get_vector(g);
    for (int i = 0; i < v.size(); ++i) {
      if (!std::isfinite(v[i])) {
        std::ostringstream os;
        os.precision(17);
        os << "a discrete update of system '" << leaf.system->GetPathName()
           << "' set discrete state group " << g << " index " << i << " to " << v[i]
           << " at t = " << context_->get_time();
        throw std::runtime_error(os.str());
      }
    }
  }
}

bool Simulator::RunUnrestricted(const std::vector<UpdateCall>& calls, long long* counter) {
  // Compute every leaf's next state from the current one, then commit all.
  // Calls are grouped by leaf (they are collected in leaf order).
  for (size_t i = 0; i < calls.size();) {
    Context& c = *leaves_[static_cast<size_t>(calls[i].leaf)].context;
    const ContinuousState& x = c.get_continuous_state();
    Eigen::VectorXd& xc_next = c.continuous_update_buffer();
    xc_next = x.get_vector();
    c.discrete_update_buffer().SetFrom(c.get_discrete_state());
    c.abstract_update_buffer().SetFrom(c.abstract_storage());
    ContinuousState xc_view(xc_next.data(), x.num_q(), x.num_v(), x.num_z());
    State next(&xc_view, &c.discrete_update_buffer(), &c.abstract_update_buffer());
    size_t j = i;
    for (; j < calls.size() && calls[j].leaf == calls[i].leaf; ++j) {
      (*calls[j].handler)(c, &next);
      ++*counter;
    }
    i = j;
  }
  bool restart = false;
  int last = -1;
  for (const UpdateCall& call : calls) {
    if (call.leaf == last) continue;
    last = call.leaf;
    const Leaf& leaf = leaves_[static_cast<size_t>(call.leaf)];
    Context& c = *leaf.context;
    CheckDiscreteFinite(leaf, c.discrete_update_buffer());
    if (!c.continuous_update_buffer().allFinite()) {
      throw std::runtime_error("an unrestricted update of system '" + leaf.system->GetPathName() +
                               "' set a continuous state to a non-finite value at t = " +
                               FormatTime(context_->get_time()));
    }
    if (reaches_derivatives_[static_cast<size_t>(call.leaf)]) {
      // Abstract state cannot be compared in general: assume it changed.
      restart = restart || c.num_abstract_states() > 0 ||
                c.continuous_update_buffer() != c.get_continuous_state_vector();
      for (int g = 0; g < c.num_discrete_state_groups() && !restart; ++g) {
        restart = c.discrete_update_buffer().get_vector(g) != c.get_discrete_state(g);
      }
    }
    c.get_mutable_continuous_state_vector() = c.continuous_update_buffer();
    c.get_mutable_discrete_state().Swap(&c.discrete_update_buffer());
    c.abstract_storage().Swap(&c.abstract_update_buffer());
  }
  return restart;
}

bool Simulator::RunDiscrete(const std::vector<Scheduled*>& due) {
  for (size_t i = 0; i < due.size();) {
    Context& c = *leaves_[static_cast<size_t>(due[i]->leaf)].context;
    DiscreteValues& next = c.discrete_update_buffer();
    next.SetFrom(c.get_discrete_state());
    size_t j = i;
    for (; j < due.size() && due[j]->leaf == due[i]->leaf; ++j) {
      due[j]->event->discrete(c, &next);
      ++stats_.discrete_updates;
    }
    i = j;
  }
  bool restart = false;
  int last = -1;
  for (Scheduled* s : due) {
    if (s->leaf == last) continue;
    last = s->leaf;
    const Leaf& leaf = leaves_[static_cast<size_t>(s->leaf)];
    Context& c = *leaf.context;
    CheckDiscreteFinite(leaf, c.discrete_update_buffer());
    if (reaches_derivatives_[static_cast<size_t>(s->leaf)]) {
      for (int g = 0; g < c.num_discrete_state_groups() && !restart; ++g) {
        restart = c.discrete_update_buffer().get_vector(g) != c.get_discrete_state(g);
      }
    }
    c.get_mutable_discrete_state().Swap(&c.discrete_update_buffer());
  }
  return restart;
}

void Simulator::RestartIntegratorIf(bool needed) {
  if (needed) {
    integrator_->Reinitialize();
    ++stats_.integrator_restarts;
  } else {
    ++stats_.restarts_avoided;
  }
}

bool Simulator::HandleDueEvents() {
  const double t = context_->get_time();
  const double horizon = t + TimeTolerance(t);
  due_.clear();
  for (Scheduled& s : scheduled_) {
    if (s.time <= horizon) due_.push_back(&s);
  }
  if (due_.empty()) return false;
  ++stats_.event_times;
  bool updated = false, restart = false;
  calls_.clear();
  for (Scheduled* s : due_) {
    if (s->event->kind == EventKind::kUnrestrictedUpdate) calls_.push_back({s->leaf, &s->event->unrestricted});
  }
  if (!calls_.empty()) {
    updated = true;
    restart = RunUnrestricted(calls_, &stats_.unrestricted_updates);
  }
  due_kind_.clear();
  for (Scheduled* s : due_) {
    if (s->event->kind == EventKind::kDiscreteUpdate) due_kind_.push_back(s);
  }
  if (!due_kind_.empty()) {
    updated = true;
    restart = RunDiscrete(due_kind_) || restart;
  }
  for (Scheduled* s : due_) {
    if (s->event->kind == EventKind::kPublish) {
      s->event->publish(*leaves_[static_cast<size_t>(s->leaf)].context);
      ++stats_.publishes;
    }
  }
  for (Scheduled* s : due_) {
    ++s->k;
    s->time = s->event->time_of(s->k);
  }
  if (updated) RestartIntegratorIf(restart);
  return true;
}

bool Simulator::HandleWitnesses() {
  const std::vector<int>& triggered = integrator_->triggered_witnesses();
  if (triggered.empty()) return false;
  calls_.clear();
  // Keep leaf order (the witnesses are listed in leaf order).
  for (int i : triggered) {
    const Witnesses::Entry& e = witnesses_->entries[static_cast<size_t>(i)];
    calls_.push_back({e.leaf, &e.witness->handler});
  }
  std::sort(calls_.begin(), calls_.end(),
            [](const UpdateCall& a, const UpdateCall& b) { return a.leaf < b.leaf; });
  RunUnrestricted(calls_, &stats_.witness_events);
  // The crossing is a discontinuity whatever the handler did: restart.
  RestartIntegratorIf(true);
  return true;
}

void Simulator::PerStepPublish() {
  for (const auto& [handler, context] : per_step_) {
    (*handler)(*context);
    ++stats_.per_step_publishes;
  }
}

void Simulator::AdvanceTo(double t_final) {
  if (!initialized_) Initialize();
  if (!(t_final >= context_->get_time()) || !std::isfinite(t_final)) {
    throw std::logic_error("Simulator::AdvanceTo(" + FormatTime(t_final) +
                           "): the target must be finite and not before the current time " +
                           FormatTime(context_->get_time()));
  }
  while (context_->get_time() < t_final) {
    HandleDueEvents();
    double t_next = std::min(NextEventTime(), t_final);
    if (t_final - t_next <= TimeTolerance(t_final)) t_next = t_final;
    while (context_->get_time() < t_next) {
      integrator_->StepNoFurtherThan(t_next);
      ++stats_.steps;
      PerStepPublish();
      if (monitor_) monitor_(*context_);
      if (HandleWitnesses()) break;  // re-plan: the handlers may have changed anything
    }
  }
}

void Simulator::AdvancePendingEvents() {
  if (!initialized_) Initialize();
  HandleDueEvents();
}

}  // namespace spinner::systems
