#pragma once
/// @file
/// LeafSystem: a block declared in its constructor.
///
/// @code
///   class Gain final : public LeafSystem {
///    public:
///     explicit Gain(int n) {
///       DeclareVectorInputPort("u", n);
///       DeclareVectorOutputPort("y", n, &Gain::CalcY);
///     }
///    private:
///     void CalcY(const Context& c, Eigen::VectorXd* y) const {
///       *y = 2.0 * get_input_port(0).Eval(c);
///     }
///   };
/// @endcode
///
/// Declarations: ports (vector or abstract), continuous state [q; v; z],
/// discrete state groups, abstract state, numeric parameters, scratch, and
/// events (periodic discrete/unrestricted update, periodic publish, per-step
/// publish, initialization, forced publish). Calc and handler methods are
/// const and receive the leaf's context.

#include <functional>
#include <memory>
#include <string>
#include <type_traits>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/framework/event.h"
#include "spinner/systems/framework/system.h"
#include "spinner/systems/framework/witness_function.h"

namespace spinner::systems {

class LeafSystem : public System {
 public:
  ~LeafSystem() override;

  std::unique_ptr<Context> CreateDefaultContext() const override;
  int num_continuous_states() const override { return nq_ + nv_ + nz_; }
  bool HasDirectFeedthrough(int input, int output) const override;

  // --- For simulators and executors -----------------------------------------
  const std::vector<PeriodicEvent>& periodic_events() const { return periodic_events_; }
  const std::vector<PublishHandler>& per_step_publish_events() const { return per_step_events_; }
  const std::vector<UnrestrictedUpdateHandler>& initialization_events() const {
    return initialization_events_;
  }
  int num_discrete_state_groups() const { return static_cast<int>(discrete_models_.size()); }
  const std::vector<WitnessFunction>& witness_functions() const { return witnesses_; }

 protected:
  LeafSystem();

  /// Resets state in a fresh context beyond the declared defaults (optional).
  virtual void SetDefaultState(Context* context) const;

  // --- Ports ----------------------------------------------------------------
  const InputPort& DeclareVectorInputPort(std::string name, int size);
  const InputPort& DeclareAbstractInputPort(std::string name, const AbstractValue& model);
  template <class T, class = std::enable_if_t<!std::is_base_of_v<AbstractValue, T>>>
  const InputPort& DeclareAbstractInputPort(std::string name, const T& model = T{}) {
    return DeclareAbstractInputPort(std::move(name), static_cast<const AbstractValue&>(Value<T>(model)));
  }

  using VectorCalc = std::function<void(const Context&, Eigen::VectorXd*)>;
  const OutputPort& DeclareVectorOutputPort(
      std::string name, int size, VectorCalc calc,
      OutputDependence dependence = OutputDependence::kInputsAndState);
  template <class MySystem>
  const OutputPort& DeclareVectorOutputPort(
      std::string name, int size, void (MySystem::*calc)(const Context&, Eigen::VectorXd*) const,
      OutputDependence dependence = OutputDependence::kInputsAndState) {
    const MySystem* self = Self<MySystem>();
    return DeclareVectorOutputPortImpl(
        std::move(name), size,
        [self, calc](const Context& c, AbstractValue* v) {
          (self->*calc)(c, &static_cast<Value<Eigen::VectorXd>*>(v)->get_mutable());
        },
        dependence);
  }

  const OutputPort& DeclareAbstractOutputPort(
      std::string name, const AbstractValue& model, OutputPort::CalcFunction calc,
      OutputDependence dependence = OutputDependence::kInputsAndState);
  template <class MySystem, class T>
  const OutputPort& DeclareAbstractOutputPort(
      std::string name, void (MySystem::*calc)(const Context&, T*) const, const T& model = T{},
      OutputDependence dependence = OutputDependence::kInputsAndState) {
    const MySystem* self = Self<MySystem>();
    return DeclareAbstractOutputPort(
        std::move(name), static_cast<const AbstractValue&>(Value<T>(model)),
        [self, calc](const Context& c, AbstractValue* v) {
          (self->*calc)(c, &static_cast<Value<T>*>(v)->get_mutable());
        },
        dependence);
  }

  // --- State and parameters -------------------------------------------------
  /// Declares continuous state [q; v; z] (once), zero or with initial values.
  void DeclareContinuousState(int num_q, int num_v, int num_z);
  void DeclareContinuousState(const Eigen::VectorXd& initial, int num_q, int num_v, int num_z);
  /// Returns the group index.
  int DeclareDiscreteState(int size);
  int DeclareDiscreteState(const Eigen::VectorXd& initial);
  int DeclareAbstractState(const AbstractValue& initial);
  template <class T, class = std::enable_if_t<!std::is_base_of_v<AbstractValue, T>>>
  int DeclareAbstractState(const T& initial) {
    return DeclareAbstractState(static_cast<const AbstractValue&>(Value<T>(initial)));
  }
  int DeclareNumericParameter(const Eigen::VectorXd& default_value);
  /// Per-context storage that is not state (see Context::get_mutable_scratch).
  template <class T>
  int DeclareScratch(const T& model) {
    return DeclareScratchValue(static_cast<const AbstractValue&>(Value<T>(model)));
  }
  int DeclareScratchValue(const AbstractValue& model);

  // --- Events -----------------------------------------------------------------
  void DeclarePeriodicDiscreteUpdateEvent(double period, double offset,
                                          DiscreteUpdateHandler handler);
  template <class MySystem>
  void DeclarePeriodicDiscreteUpdateEvent(
      double period, double offset, void (MySystem::*handler)(const Context&, DiscreteValues*) const) {
    const MySystem* self = Self<MySystem>();
    DeclarePeriodicDiscreteUpdateEvent(
        period, offset, [self, handler](const Context& c, DiscreteValues* d) { (self->*handler)(c, d); });
  }
  void DeclarePeriodicUnrestrictedUpdateEvent(double period, double offset,
                                              UnrestrictedUpdateHandler handler);
  template <class MySystem>
  void DeclarePeriodicUnrestrictedUpdateEvent(
      double period, double offset, void (MySystem::*handler)(const Context&, State*) const) {
    const MySystem* self = Self<MySystem>();
    DeclarePeriodicUnrestrictedUpdateEvent(
        period, offset, [self, handler](const Context& c, State* s) { (self->*handler)(c, s); });
  }
  void DeclarePeriodicPublishEvent(double period, double offset, PublishHandler handler);
  template <class MySystem>
  void DeclarePeriodicPublishEvent(double period, double offset,
                                   void (MySystem::*handler)(const Context&) const) {
    const MySystem* self = Self<MySystem>();
    DeclarePeriodicPublishEvent(period, offset,
                                [self, handler](const Context& c) { (self->*handler)(c); });
  }
  /// Runs after Simulator::Initialize and after every integration step.
  void DeclarePerStepPublishEvent(PublishHandler handler);
  template <class MySystem>
  void DeclarePerStepPublishEvent(void (MySystem::*handler)(const Context&) const) {
    const MySystem* self = Self<MySystem>();
    DeclarePerStepPublishEvent([self, handler](const Context& c) { (self->*handler)(c); });
  }
  /// Runs once in Simulator::Initialize; may set any state.
  void DeclareInitializationEvent(UnrestrictedUpdateHandler handler);
  template <class MySystem>
  void DeclareInitializationEvent(void (MySystem::*handler)(const Context&, State*) const) {
    const MySystem* self = Self<MySystem>();
    DeclareInitializationEvent([self, handler](const Context& c, State* s) { (self->*handler)(c, s); });
  }
  /// Runs when someone calls ForcedPublish(context).
  void DeclareForcedPublishEvent(PublishHandler handler);
  template <class MySystem>
  void DeclareForcedPublishEvent(void (MySystem::*handler)(const Context&) const) {
    const MySystem* self = Self<MySystem>();
    DeclareForcedPublishEvent([self, handler](const Context& c) { (self->*handler)(c); });
  }

  /// A zero-crossing event: `calc` is g(context); `handler` runs at the
  /// crossing (an unrestricted update). See witness_function.h.
  void DeclareWitnessFunction(std::string name, WitnessDirection direction,
                              std::function<double(const Context&)> calc,
                              UnrestrictedUpdateHandler handler);
  template <class MySystem>
  void DeclareWitnessFunction(std::string name, WitnessDirection direction,
                              double (MySystem::*calc)(const Context&) const,
                              void (MySystem::*handler)(const Context&, State*) const) {
    const MySystem* self = Self<MySystem>();
    DeclareWitnessFunction(
        std::move(name), direction, [self, calc](const Context& c) { return (self->*calc)(c); },
        [self, handler](const Context& c, State* s) { (self->*handler)(c, s); });
  }

  void DoForcedPublish(const Context& context) const override;

 private:
  const OutputPort& DeclareVectorOutputPortImpl(std::string name, int size,
                                                OutputPort::CalcFunction calc,
                                                OutputDependence dependence);
  template <class MySystem>
  const MySystem* Self() const {
    static_assert(std::is_base_of_v<LeafSystem, MySystem>, "handler must be a member of the system");
    return static_cast<const MySystem*>(this);
  }
  void CheckPeriodic(const char* what, double period, double offset) const;

  int nq_ = 0, nv_ = 0, nz_ = 0;
  bool continuous_declared_ = false;
  Eigen::VectorXd continuous_initial_;
  std::vector<Eigen::VectorXd> discrete_models_;
  std::vector<std::unique_ptr<AbstractValue>> abstract_models_;
  std::vector<Eigen::VectorXd> parameter_defaults_;
  std::vector<std::unique_ptr<AbstractValue>> scratch_models_;
  std::vector<PeriodicEvent> periodic_events_;
  std::vector<PublishHandler> per_step_events_;
  std::vector<UnrestrictedUpdateHandler> initialization_events_;
  std::vector<PublishHandler> forced_publish_events_;
  std::vector<WitnessFunction> witnesses_;
};

}  // namespace spinner::systems
