#include "spinner/systems/framework/leaf_system.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinner::systems {

LeafSystem::LeafSystem() = default;
LeafSystem::~LeafSystem() = default;

void LeafSystem::SetDefaultState(Context*) const {}

std::unique_ptr<Context> LeafSystem::CreateDefaultContext() const {
  auto context = std::make_unique<Context>(this);
  Eigen::VectorXd xc0 = continuous_declared_ ? continuous_initial_ : Eigen::VectorXd();
  context->InitLeafStorage(num_input_ports(), nq_, nv_, nz_, xc0);
  for (const auto& g : discrete_models_) context->discrete_storage().AddGroup(g);
  for (const auto& a : abstract_models_) context->abstract_storage().Add(a->Clone());
  context->parameter_storage() = parameter_defaults_;
  for (const auto& s : scratch_models_) context->scratch_storage().push_back(s->Clone());
  auto& cache = context->cache_storage();
  cache.resize(static_cast<size_t>(num_output_ports()));
  for (int i = 0; i < num_output_ports(); ++i) {
    cache[static_cast<size_t>(i)].value = get_output_port(i).Allocate();
  }
  SetDefaultState(context.get());
  context->FinalizeLeafStorage();
  return context;
}

bool LeafSystem::HasDirectFeedthrough(int input, int output) const {
  get_input_port(input);  // range checks with good messages
  const auto& port = static_cast<const LeafOutputPort&>(get_output_port(output));
  return port.dependence() == OutputDependence::kInputsAndState;
}

const InputPort& LeafSystem::DeclareVectorInputPort(std::string name, int size) {
  if (size < 0) {
    throw std::logic_error("system '" + GetPathName() + "': input port '" + name +
                           "' has negative size " + std::to_string(size));
  }
  return AddInputPort(std::move(name), PortDataType::kVector, size,
                      AbstractValue::Make<Eigen::VectorXd>(Eigen::VectorXd::Zero(size)));
}

const InputPort& LeafSystem::DeclareAbstractInputPort(std::string name,
                                                      const AbstractValue& model) {
  return AddInputPort(std::move(name), PortDataType::kAbstract, -1, model.Clone());
}

const OutputPort& LeafSystem::DeclareVectorOutputPort(std::string name, int size, VectorCalc calc,
                                                      OutputDependence dependence) {
  if (size < 0) {
    throw std::logic_error("system '" + GetPathName() + "': output port '" + name +
                           "' has negative size " + std::to_string(size));
  }
  if (!calc) {
    throw std::logic_error("system '" + GetPathName() + "': output port '" + name +
                           "' has no Calc function");
  }
  return DeclareVectorOutputPortImpl(
      std::move(name), size,
      [calc = std::move(calc)](const Context& c, AbstractValue* v) {
        calc(c, &static_cast<Value<Eigen::VectorXd>*>(v)->get_mutable());
      },
      dependence);
}

const OutputPort& LeafSystem::DeclareVectorOutputPortImpl(std::string name, int size,
                                                          OutputPort::CalcFunction calc,
                                                          OutputDependence dependence) {
  if (size < 0) {
    throw std::logic_error("system '" + GetPathName() + "': output port '" + name +
                           "' has negative size " + std::to_string(size));
  }
  CheckNewPortName(name, false);
  return AddOutputPort(std::make_unique<LeafOutputPort>(
      this, num_output_ports(), std::move(name), PortDataType::kVector, size,
      AbstractValue::Make<Eigen::VectorXd>(Eigen::VectorXd::Zero(size)), std::move(calc),
      dependence));
}

const OutputPort& LeafSystem::DeclareAbstractOutputPort(std::string name,
                                                        const AbstractValue& model,
                                                        OutputPort::CalcFunction calc,
                                                        OutputDependence dependence) {
  CheckNewPortName(name, false);
  return AddOutputPort(std::make_unique<LeafOutputPort>(this, num_output_ports(), std::move(name),
                                                        PortDataType::kAbstract, -1, model.Clone(),
                                                        std::move(calc), dependence));
}

void LeafSystem::DeclareContinuousState(int num_q, int num_v, int num_z) {
  DeclareContinuousState(Eigen::VectorXd::Zero(num_q + num_v + num_z), num_q, num_v, num_z);
}

void LeafSystem::DeclareContinuousState(const Eigen::VectorXd& initial, int num_q, int num_v,
                                        int num_z) {
  if (continuous_declared_) {
    throw std::logic_error("system '" + GetPathName() + "' declared continuous state twice");
  }
  if (num_q < 0 || num_v < 0 || num_z < 0 || initial.size() != num_q + num_v + num_z) {
    throw std::logic_error("system '" + GetPathName() + "': continuous state of sizes q " +
                           std::to_string(num_q) + ", v " + std::to_string(num_v) + ", z " +
                           std::to_string(num_z) + " needs an initial vector of size " +
                           std::to_string(num_q + num_v + num_z) + ", got " +
                           std::to_string(initial.size()));
  }
  if (!initial.allFinite()) {
    throw std::logic_error("system '" + GetPathName() + "': initial continuous state is not finite");
  }
  continuous_declared_ = true;
  nq_ = num_q;
  nv_ = num_v;
  nz_ = num_z;
  continuous_initial_ = initial;
}

int LeafSystem::DeclareDiscreteState(int size) {
  return DeclareDiscreteState(Eigen::VectorXd::Zero(size));
}

int LeafSystem::DeclareDiscreteState(const Eigen::VectorXd& initial) {
  if (!initial.allFinite()) {
    throw std::logic_error("system '" + GetPathName() + "': initial discrete state is not finite");
  }
  discrete_models_.push_back(initial);
  return static_cast<int>(discrete_models_.size()) - 1;
}

int LeafSystem::DeclareAbstractState(const AbstractValue& initial) {
  abstract_models_.push_back(initial.Clone());
  return static_cast<int>(abstract_models_.size()) - 1;
}

int LeafSystem::DeclareNumericParameter(const Eigen::VectorXd& default_value) {
  parameter_defaults_.push_back(default_value);
  return static_cast<int>(parameter_defaults_.size()) - 1;
}

int LeafSystem::DeclareScratchValue(const AbstractValue& model) {
  scratch_models_.push_back(model.Clone());
  return static_cast<int>(scratch_models_.size()) - 1;
}

void LeafSystem::CheckPeriodic(const char* what, double period, double offset) const {
  auto format = [](double v) {
    std::ostringstream os;
    os.precision(17);
    os << v;
    return os.str();
  };
  if (!(std::isfinite(period) && period > 0.0)) {
    throw std::logic_error("system '" + GetPathName() + "': " + what +
                           " period must be positive and finite, got " + format(period));
  }
  if (!(std::isfinite(offset) && offset >= 0.0)) {
    throw std::logic_error("system '" + GetPathName() + "': " + what +
                           " offset must be >= 0 and finite, got " + format(offset));
  }
}

void LeafSystem::DeclarePeriodicDiscreteUpdateEvent(double period, double offset,
                                                    DiscreteUpdateHandler handler) {
  CheckPeriodic("periodic discrete update", period, offset);
  PeriodicEvent e;
  e.period = period;
  e.offset = offset;
  e.kind = EventKind::kDiscreteUpdate;
  e.discrete = std::move(handler);
  periodic_events_.push_back(std::move(e));
}

void LeafSystem::DeclarePeriodicUnrestrictedUpdateEvent(double period, double offset,
                                                        UnrestrictedUpdateHandler handler) {
  CheckPeriodic("periodic unrestricted update", period, offset);
  PeriodicEvent e;
  e.period = period;
  e.offset = offset;
  e.kind = EventKind::kUnrestrictedUpdate;
  e.unrestricted = std::move(handler);
  periodic_events_.push_back(std::move(e));
}

void LeafSystem::DeclarePeriodicPublishEvent(double period, double offset, PublishHandler handler) {
  CheckPeriodic("periodic publish", period, offset);
  PeriodicEvent e;
  e.period = period;
  e.offset = offset;
  e.kind = EventKind::kPublish;
  e.publish = std::move(handler);
  periodic_events_.push_back(std::move(e));
}

void LeafSystem::DeclarePerStepPublishEvent(PublishHandler handler) {
  per_step_events_.push_back(std::move(handler));
}

void LeafSystem::DeclareInitializationEvent(UnrestrictedUpdateHandler handler) {
  initialization_events_.push_back(std::move(handler));
}

void LeafSystem::DeclareForcedPublishEvent(PublishHandler handler) {
  forced_publish_events_.push_back(std::move(handler));
}

void LeafSystem::DeclareWitnessFunction(std::string name, WitnessDirection direction,
                                        std::function<double(const Context&)> calc,
                                        UnrestrictedUpdateHandler handler) {
  if (!calc || !handler) {
    throw std::logic_error("system '" + GetPathName() + "': witness function '" + name +
                           "' needs both a function and a handler");
  }
  WitnessFunction w;
  w.name = std::move(name);
  w.direction = direction;
  w.calc = std::move(calc);
  w.handler = std::move(handler);
  witnesses_.push_back(std::move(w));
}

void LeafSystem::DoForcedPublish(const Context& context) const {
  for (const auto& h : forced_publish_events_) h(context);
}

}  // namespace spinner::systems
