#include "spinner/systems/framework/system.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinner::systems {

System::~System() = default;

void System::set_name(std::string name) {
  if (builder_token_ != nullptr) {
    throw std::logic_error("System::set_name('" + name + "'): system '" + name_ +
                           "' was already added to a DiagramBuilder; name it before adding it");
  }
  if (name.find("::") != std::string::npos) {
    throw std::logic_error("System::set_name('" + name + "'): names may not contain '::'");
  }
  name_ = std::move(name);
}

std::string System::GetPathName() const {
  const std::string own = name_.empty() ? std::string("<unnamed>") : name_;
  return (parent_ != nullptr ? parent_->GetPathName() : std::string()) + "::" + own;
}

std::string System::ListPorts(bool input) const {
  std::string list;
  const int n = input ? num_input_ports() : num_output_ports();
  for (int i = 0; i < n; ++i) {
    if (i > 0) list += ", ";
    list += input ? inputs_[static_cast<size_t>(i)]->get_name()
                  : outputs_[static_cast<size_t>(i)]->get_name();
  }
  return n == 0 ? std::string("none") : list;
}

void System::ThrowNoSuchPort(int index, bool input) const {
  throw std::out_of_range("system '" + GetPathName() + "' has no " + (input ? "input" : "output") +
                          " port " + std::to_string(index) + " (it has " +
                          std::to_string(input ? num_input_ports() : num_output_ports()) + ": " +
                          ListPorts(input) + ")");
}

const InputPort& System::get_input_port() const {
  if (num_input_ports() != 1) {
    throw std::logic_error("system '" + GetPathName() + "' has " +
                           std::to_string(num_input_ports()) +
                           " input ports, so get_input_port() needs an index or name (ports: " +
                           ListPorts(true) + ")");
  }
  return *inputs_[0];
}

const OutputPort& System::get_output_port() const {
  if (num_output_ports() != 1) {
    throw std::logic_error("system '" + GetPathName() + "' has " +
                           std::to_string(num_output_ports()) +
                           " output ports, so get_output_port() needs an index or name (ports: " +
                           ListPorts(false) + ")");
  }
  return *outputs_[0];
}

bool System::HasInputPort(std::string_view name) const {
  for (const auto& p : inputs_) {
    if (p->get_name() == name) return true;
  }
  return false;
}

bool System::HasOutputPort(std::string_view name) const {
  for (const auto& p : outputs_) {
    if (p->get_name() == name) return true;
  }
  return false;
}

const InputPort& System::GetInputPort(std::string_view name) const {
  for (const auto& p : inputs_) {
    if (p->get_name() == name) return *p;
  }
  throw std::logic_error("system '" + GetPathName() + "' has no input port named '" +
                         std::string(name) + "' (input ports: " + ListPorts(true) + ")");
}

const OutputPort& System::GetOutputPort(std::string_view name) const {
  for (const auto& p : outputs_) {
    if (p->get_name() == name) return *p;
  }
  throw std::logic_error("system '" + GetPathName() + "' has no output port named '" +
                         std::string(name) + "' (output ports: " + ListPorts(false) + ")");
}

void System::CheckNewPortName(const std::string& name, bool input) const {
  if (name.empty()) {
    throw std::logic_error("system '" + GetPathName() + "': a port name may not be empty");
  }
  if (input ? HasInputPort(name) : HasOutputPort(name)) {
    throw std::logic_error("system '" + GetPathName() + "' already has an " +
                           (input ? "input" : "output") + " port named '" + name + "'");
  }
}

InputPort& System::AddInputPort(std::string name, PortDataType type, int size,
                                std::unique_ptr<AbstractValue> model) {
  CheckNewPortName(name, true);
  inputs_.push_back(std::make_unique<InputPort>(this, num_input_ports(), std::move(name), type,
                                                size, std::move(model)));
  return *inputs_.back();
}

OutputPort& System::AddOutputPort(std::unique_ptr<OutputPort> port) {
  CheckNewPortName(port->get_name(), false);
  outputs_.push_back(std::move(port));
  return *outputs_.back();
}

bool System::HasAnyDirectFeedthrough() const {
  for (int i = 0; i < num_input_ports(); ++i) {
    for (int o = 0; o < num_output_ports(); ++o) {
      if (HasDirectFeedthrough(i, o)) return true;
    }
  }
  return false;
}

void System::ThrowWrongContext(const Context& context) const {
  throw std::logic_error("a context of system '" + context.get_system().GetPathName() +
                         "' was passed to system '" + GetPathName() + "'");
}

void System::CalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const {
  ValidateContext(context);
  if (derivatives->size() != context.num_continuous_states()) {
    throw std::logic_error("CalcTimeDerivatives on system '" + GetPathName() + "': it has " +
                           std::to_string(context.num_continuous_states()) +
                           " continuous states but the derivative vector has size " +
                           std::to_string(derivatives->size()));
  }
  DoCalcTimeDerivatives(context, derivatives);
  if (!context.is_leaf()) return;  // each leaf checked its own segment
  const double* d = derivatives->data();
  const int n = derivatives->size();
  for (int i = 0; i < n; ++i) {
    if (!std::isfinite(d[i])) {
      const ContinuousState& x = context.get_continuous_state();
      std::ostringstream os;
      const char* kind = i < x.num_q() ? "q" : (i < x.num_q() + x.num_v() ? "v" : "z");
      const int local = i < x.num_q() ? i : (i < x.num_q() + x.num_v() ? i - x.num_q()
                                                                      : i - x.num_q() - x.num_v());
      os.precision(17);
      os << "the time derivative of continuous state " << i << " (" << kind << "[" << local
         << "]) of system '" << GetPathName() << "' is " << d[i] << " at t = " << context.get_time();
      throw std::runtime_error(os.str());
    }
  }
}

void System::DoCalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const {
  if (derivatives->size() != 0) {
    throw std::logic_error("system '" + GetPathName() + "' declares " +
                           std::to_string(context.num_continuous_states()) +
                           " continuous states but does not override DoCalcTimeDerivatives");
  }
}

void System::ForcedPublish(const Context& context) const {
  ValidateContext(context);
  DoForcedPublish(context);
}

void System::DoForcedPublish(const Context&) const {}

void System::ProjectState(Context* context) const {
  ValidateContext(*context);
  DoProjectState(context);
}

double System::CalcConstraintError(const Context& context) const {
  ValidateContext(context);
  return DoCalcConstraintError(context);
}

void System::DoProjectState(Context*) const {}

double System::DoCalcConstraintError(const Context&) const { return 0.0; }

}  // namespace spinner::systems
