#pragma once
/// @file
/// OutputPort: a value a system computes from its context. A leaf's output is
/// computed by its Calc function into a value cached in the context; a
/// diagram's exported output forwards to the subsystem port it exports.

#include <functional>
#include <memory>
#include <string>
#include <utility>

#include <Eigen/Core>

#include "spinner/systems/framework/abstract_value.h"
#include "spinner/systems/framework/context.h"
#include "spinner/systems/framework/input_port.h"
#include "spinner/systems/framework/port_data_type.h"

namespace spinner::systems {

class System;

class OutputPort {
 public:
  virtual ~OutputPort() = default;
  OutputPort(const OutputPort&) = delete;
  OutputPort& operator=(const OutputPort&) = delete;

  const std::string& get_name() const { return name_; }
  int get_index() const { return index_; }
  PortDataType get_data_type() const { return type_; }
  /// Vector size; -1 for abstract ports.
  int size() const { return size_; }
  const System& get_system() const { return *system_; }
  const AbstractValue& model_value() const { return *model_; }
  std::unique_ptr<AbstractValue> Allocate() const { return model_->Clone(); }
  /// "output port 'y' (vector[3]) of system '::root::gain'".
  std::string GetDescription() const;
  std::string GetTypeDescription() const;

  const Eigen::VectorXd& Eval(const Context& context) const {
    if (type_ != PortDataType::kVector) ThrowNotVector();
    return static_cast<const Value<Eigen::VectorXd>&>(EvalAbstract(context)).get();
  }
  template <class T>
  const T& Eval(const Context& context) const {
    return EvalAbstract(context).get_value<T>();
  }
  const AbstractValue& EvalAbstract(const Context& context) const {
    if (&context.get_system() != system_) ThrowWrongContext(context);
    if (calc_) {  // a leaf port: computed into the context's cache entry
      const OutputCacheEntry& entry = context.cache_entry(index_);
      if (entry.epoch != context.epoch()) {
        calc_(context, entry.value.get());
        entry.epoch = context.epoch();
      }
      return *entry.value;
    }
    return DoEvalAbstract(context);
  }

  using CalcFunction = std::function<void(const Context&, AbstractValue*)>;

  /// The leaf port (and its context) that computes this port's value in
  /// `context`: itself for a leaf port; the exported port, recursively, for a
  /// diagram's. (Used for dependency analysis.)
  virtual std::pair<const OutputPort*, const Context*> ResolveToLeaf(const Context& context) const {
    return {this, &context};
  }

 protected:
  OutputPort(const System* system, int index, std::string name, PortDataType type, int size,
             std::unique_ptr<AbstractValue> model, CalcFunction calc = nullptr);
  /// Ports without a Calc function (a diagram's exported outputs) forward here.
  virtual const AbstractValue& DoEvalAbstract(const Context& context) const = 0;
  const CalcFunction& calc_function() const { return calc_; }

 private:
  [[noreturn]] void ThrowNotVector() const;
  [[noreturn]] void ThrowWrongContext(const Context& context) const;

  const System* system_;
  int index_;
  std::string name_;
  PortDataType type_;
  int size_;
  std::unique_ptr<AbstractValue> model_;
  CalcFunction calc_;
};

/// A leaf system's output port: Calc into the context's cache entry.
class LeafOutputPort final : public OutputPort {
 public:
  LeafOutputPort(const System* system, int index, std::string name, PortDataType type, int size,
                 std::unique_ptr<AbstractValue> model, CalcFunction calc,
                 OutputDependence dependence);
  OutputDependence dependence() const { return dependence_; }
  /// Computes the value into `out` without touching the cache.
  void Calc(const Context& context, AbstractValue* out) const { calc_function()(context, out); }

 private:
  // Never reached: EvalAbstract handles ports with a Calc function inline.
  const AbstractValue& DoEvalAbstract(const Context& context) const override;
  OutputDependence dependence_;
};

inline const AbstractValue& InputPort::EvalSource(const InputSlot& slot) {
  return slot.source_port->EvalAbstract(*slot.source_context);
}

}  // namespace spinner::systems
