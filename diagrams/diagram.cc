#include "spinner/diagrams/diagram.h"

#include <algorithm>
#include <functional>
#include <stdexcept>

namespace spinner::systems {
namespace {

/// An exported output: evaluates the subsystem's port in the child context.
class DiagramOutputPort final : public OutputPort {
 public:
  DiagramOutputPort(const System* diagram, int index, std::string name, int subsystem,
                    const OutputPort* source)
      : OutputPort(diagram, index, std::move(name), source->get_data_type(), source->size(),
                   source->Allocate()),
        subsystem_(subsystem), source_(source) {}

 private:
  std::pair<const OutputPort*, const Context*> ResolveToLeaf(const Context& context) const override {
    return source_->ResolveToLeaf(context.get_child(subsystem_));
  }

 private:
  const AbstractValue& DoEvalAbstract(const Context& context) const override {
    return source_->EvalAbstract(context.get_child(subsystem_));
  }
  int subsystem_;
  const OutputPort* source_;
};

const Context* FindContext(const System& subsystem, const Context& context) {
  if (&context.get_system() == &subsystem) return &context;
  for (int i = 0; i < context.num_children(); ++i) {
    if (const Context* found = FindContext(subsystem, context.get_child(i))) return found;
  }
  return nullptr;
}

}  // namespace

Diagram::Diagram(std::vector<std::unique_ptr<System>> systems, std::vector<Connection> connections,
                 std::vector<ExportedInput> inputs, std::vector<ExportedOutput> outputs)
    : systems_(std::move(systems)), connections_(std::move(connections)),
      exported_inputs_(std::move(inputs)), exported_outputs_(std::move(outputs)) {
  set_name("diagram");
  for (auto& s : systems_) s->set_parent(this);
  for (const ExportedInput& in : exported_inputs_) {
    const InputPort& first = systems_[static_cast<size_t>(in.destinations.front().system)]
                                 ->get_input_port(in.destinations.front().port);
    AddInputPort(in.name, first.get_data_type(), first.size(), first.model_value().Clone());
  }
  for (const ExportedOutput& out : exported_outputs_) {
    const OutputPort& source =
        systems_[static_cast<size_t>(out.source.system)]->get_output_port(out.source.port);
    AddOutputPort(std::make_unique<DiagramOutputPort>(this, num_output_ports(), out.name,
                                                      out.source.system, &source));
  }
  ComputeFeedthrough();
  for (const auto& sub : systems_) has_projection_ = has_projection_ || sub->HasStateProjection();
}

Diagram::~Diagram() = default;

void Diagram::ComputeFeedthrough() {
  // Reachability from each exported input through connections and the
  // subsystems' own feedthrough.
  feedthrough_.assign(exported_inputs_.size(), std::vector<bool>(exported_outputs_.size(), false));
  for (size_t i = 0; i < exported_inputs_.size(); ++i) {
    std::vector<std::vector<bool>> reached_out(systems_.size());
    for (size_t s = 0; s < systems_.size(); ++s) {
      reached_out[s].assign(static_cast<size_t>(systems_[s]->num_output_ports()), false);
    }
    std::vector<PortRef> frontier = exported_inputs_[i].destinations;  // input ports
    while (!frontier.empty()) {
      const PortRef in = frontier.back();
      frontier.pop_back();
      const System& sys = *systems_[static_cast<size_t>(in.system)];
      for (int o = 0; o < sys.num_output_ports(); ++o) {
        auto&& seen = reached_out[static_cast<size_t>(in.system)][static_cast<size_t>(o)];
        if (seen || !sys.HasDirectFeedthrough(in.port, o)) continue;
        seen = true;
        for (const Connection& c : connections_) {
          if (c.source.system == in.system && c.source.port == o) frontier.push_back(c.destination);
        }
      }
    }
    for (size_t o = 0; o < exported_outputs_.size(); ++o) {
      const PortRef src = exported_outputs_[o].source;
      feedthrough_[i][o] = reached_out[static_cast<size_t>(src.system)][static_cast<size_t>(src.port)];
    }
  }
}

std::unique_ptr<Context> Diagram::CreateDefaultContext() const {
  auto context = std::make_unique<Context>(this);
  std::vector<std::unique_ptr<Context>> children;
  children.reserve(systems_.size());
  for (const auto& s : systems_) children.push_back(s->CreateDefaultContext());
  context->AdoptChildren(num_input_ports(), std::move(children));
  for (const Connection& c : connections_) {
    InputSlot& slot =
        context->get_mutable_child(c.destination.system).input_slot(c.destination.port);
    slot.source_port = &systems_[static_cast<size_t>(c.source.system)]->get_output_port(c.source.port);
    slot.source_context = &context->get_child(c.source.system);
  }
  for (size_t k = 0; k < exported_inputs_.size(); ++k) {
    for (const PortRef& d : exported_inputs_[k].destinations) {
      context->get_mutable_child(d.system).input_slot(d.port).forward =
          &context->input_slot(static_cast<int>(k));
    }
  }
  context->set_derivative_inputs(OrderDerivativeInputs(*context));
  return context;
}

std::vector<Context::PortInContext> Diagram::OrderDerivativeInputs(const Context& context) {
  // Depth-first from the inputs of every leaf with continuous state, through
  // outputs with direct feedthrough; post-order is a dependency order. (For a
  // diagram used as the root; a nested diagram's list is not used.) Only
  // vector ports are listed: an abstract input (a point cloud, a map) that a
  // derivative does not read must not be computed at every evaluation; it is
  // pulled lazily as before if it is read.
  std::vector<Context::PortInContext> order;
  std::vector<Context::PortInContext> visited;
  std::function<void(const Context&)> visit_inputs;
  auto visit_port = [&](const OutputPort* port, const Context* ctx) {
    const Context::PortInContext key{port, ctx};
    if (std::find(visited.begin(), visited.end(), key) != visited.end()) return;
    visited.push_back(key);
    if (port->get_data_type() != PortDataType::kVector) return;
    const auto* leaf_port = dynamic_cast<const LeafOutputPort*>(port);
    if (leaf_port != nullptr && leaf_port->dependence() == OutputDependence::kInputsAndState) {
      visit_inputs(*ctx);
    }
    order.push_back(key);
  };
  visit_inputs = [&](const Context& leaf) {
    const System& sys = leaf.get_system();
    for (int i = 0; i < sys.num_input_ports(); ++i) {
      const InputSlot& slot = sys.get_input_port(i).ResolveSlot(leaf);
      if (slot.source_port == nullptr) continue;
      const auto [port, ctx] = slot.source_port->ResolveToLeaf(*slot.source_context);
      visit_port(port, ctx);
    }
  };
  for (const Context* leaf : context.continuous_leaves()) visit_inputs(*leaf);
  return order;
}

int Diagram::num_continuous_states() const {
  int n = 0;
  for (const auto& s : systems_) n += s->num_continuous_states();
  return n;
}

bool Diagram::HasDirectFeedthrough(int input, int output) const {
  get_input_port(input);
  get_output_port(output);
  return feedthrough_[static_cast<size_t>(input)][static_cast<size_t>(output)];
}

const System& Diagram::get_subsystem(int index) const {
  if (index < 0 || index >= num_subsystems()) {
    throw std::out_of_range("diagram '" + GetPathName() + "' has no subsystem " +
                            std::to_string(index) + " (it has " + std::to_string(num_subsystems()) +
                            ")");
  }
  return *systems_[static_cast<size_t>(index)];
}

const System& Diagram::GetSubsystemByName(std::string_view name) const {
  std::string names;
  for (const auto& s : systems_) {
    if (s->get_name() == name) return *s;
    names += (names.empty() ? "" : ", ") + s->get_name();
  }
  throw std::logic_error("diagram '" + GetPathName() + "' has no subsystem named '" +
                         std::string(name) + "' (subsystems: " + names + ")");
}

const Context& Diagram::GetSubsystemContext(const System& subsystem, const Context& context) const {
  ValidateContext(context);
  const Context* found = FindContext(subsystem, context);
  if (found == nullptr) {
    throw std::logic_error("system '" + subsystem.GetPathName() +
                           "' is not a subsystem of diagram '" + GetPathName() + "'");
  }
  return *found;
}

Context& Diagram::GetMutableSubsystemContext(const System& subsystem, Context* context) const {
  // The tree is owned by *context, which we hold mutably.
  return const_cast<Context&>(GetSubsystemContext(subsystem, *context));
}

void Diagram::DoCalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const {
  // Evaluate what the derivatives read in dependency order, so that each pull
  // below finds its inputs cached (deep recursion costs mispredicted returns).
  for (const auto& [port, ctx] : context.derivative_inputs()) port->EvalAbstract(*ctx);
  for (Context* leaf : context.continuous_leaves()) {
    const ContinuousState& x = leaf->get_continuous_state();
    ContinuousState d(derivatives->data() + leaf->continuous_offset_in(context), x.num_q(),
                      x.num_v(), x.num_z());
    leaf->get_system().CalcTimeDerivatives(*leaf, &d);
  }
}

void Diagram::DoForcedPublish(const Context& context) const {
  for (int i = 0; i < num_subsystems(); ++i) {
    systems_[static_cast<size_t>(i)]->ForcedPublish(context.get_child(i));
  }
}

}  // namespace spinner::systems

namespace spinner::systems {

void Diagram::DoProjectState(Context* context) const {
  for (int i = 0; i < num_subsystems(); ++i) {
    const System& sub = *systems_[static_cast<size_t>(i)];
    if (sub.HasStateProjection()) sub.ProjectState(&context->get_mutable_child(i));
  }
}

double Diagram::DoCalcConstraintError(const Context& context) const {
  double error = 0.0;
  for (int i = 0; i < num_subsystems(); ++i) {
    const System& sub = *systems_[static_cast<size_t>(i)];
    if (sub.HasStateProjection()) error = std::max(error, sub.CalcConstraintError(context.get_child(i)));
  }
  return error;
}

}  // namespace spinner::systems
