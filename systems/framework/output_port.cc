#include "spinner/systems/framework/output_port.h"

#include <stdexcept>

#include "spinner/systems/framework/system.h"

namespace spinner::systems {
OutputPort::OutputPort(const System* system, int index, std::string name, PortDataType type,
                       int size, std::unique_ptr<AbstractValue> model, CalcFunction calc)
    : system_(system), index_(index), name_(std::move(name)), type_(type), size_(size),
      model_(std::move(model)), calc_(std::move(calc)) {}

std::string OutputPort::GetTypeDescription() const { return DescribePortType(type_, size_, *model_); }

std::string OutputPort::GetDescription() const {
  return "output port '" + name_ + "' (" + GetTypeDescription() + ") of system '" +
         system_->GetPathName() + "'";
}

void OutputPort::ThrowNotVector() const {
  throw std::logic_error(GetDescription() +
                         " is abstract; read it with Eval<T>() for its value type");
}

void OutputPort::ThrowWrongContext(const Context& context) const {
  throw std::logic_error("Eval of " + GetDescription() + " was given a context of system '" +
                         context.get_system().GetPathName() + "'");
}

LeafOutputPort::LeafOutputPort(const System* system, int index, std::string name,
                               PortDataType type, int size, std::unique_ptr<AbstractValue> model,
                               CalcFunction calc, OutputDependence dependence)
    : OutputPort(system, index, std::move(name), type, size, std::move(model), std::move(calc)),
      dependence_(dependence) {
  if (!calc_function()) {
    throw std::logic_error("system '" + system->GetPathName() + "': output port '" + get_name() +
                           "' has no Calc function");
  }
}

const AbstractValue& LeafOutputPort::DoEvalAbstract(const Context& context) const {
  return EvalAbstract(context);
}

}  // namespace spinner::systems
