#pragma once
/// @file
/// System: the interface every block has — named ports, a context factory,
/// time derivatives, direct-feedthrough facts. LeafSystem (one block) and
/// Diagram (blocks wired together) are the two kinds.
///
/// A System is immutable once built. All that changes lives in a Context made
/// by CreateDefaultContext(); the same system can run in many contexts.

#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "spinner/systems/framework/context.h"
#include "spinner/systems/framework/continuous_state.h"
#include "spinner/systems/framework/input_port.h"
#include "spinner/systems/framework/output_port.h"

namespace spinner::systems {

class System {
 public:
  virtual ~System();
  System(const System&) = delete;
  System& operator=(const System&) = delete;

  // --- Names ------------------------------------------------------------------
  const std::string& get_name() const { return name_; }
  /// Names may be set until the system is added to a DiagramBuilder.
  void set_name(std::string name);
  /// "::outer::inner::gain": the names from the root diagram down.
  std::string GetPathName() const;
  /// The diagram that contains this system, or nullptr.
  const System* get_parent() const { return parent_; }

  // --- Ports ------------------------------------------------------------------
  int num_input_ports() const { return static_cast<int>(inputs_.size()); }
  int num_output_ports() const { return static_cast<int>(outputs_.size()); }
  /// Throws, naming the system and its ports, if there is no such port.
  const InputPort& get_input_port(int index) const {
    if (static_cast<size_t>(index) >= inputs_.size()) ThrowNoSuchPort(index, true);
    return *inputs_[static_cast<size_t>(index)];
  }
  const OutputPort& get_output_port(int index) const {
    if (static_cast<size_t>(index) >= outputs_.size()) ThrowNoSuchPort(index, false);
    return *outputs_[static_cast<size_t>(index)];
  }
  /// The only input (output) port; throws unless there is exactly one.
  const InputPort& get_input_port() const;
  const OutputPort& get_output_port() const;
  const InputPort& GetInputPort(std::string_view name) const;
  const OutputPort& GetOutputPort(std::string_view name) const;
  bool HasInputPort(std::string_view name) const;
  bool HasOutputPort(std::string_view name) const;

  // --- Contexts and dynamics --------------------------------------------------
  virtual std::unique_ptr<Context> CreateDefaultContext() const = 0;
  virtual int num_continuous_states() const = 0;
  /// Evaluates xdot = f(t, x, u) into `derivatives` (sized like the context's
  /// continuous state). Throws if a derivative is NaN or infinite, naming the
  /// system, the state index and the time.
  void CalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const;
  /// True if output `output` may depend on input `input` without delay.
  virtual bool HasDirectFeedthrough(int input, int output) const = 0;
  bool HasAnyDirectFeedthrough() const;
  /// Runs the forced-publish handlers of this system (all leaves, for a diagram).
  void ForcedPublish(const Context& context) const;

  /// Invariants of the continuous state (e.g. unit quaternions). A system that
  /// has them overrides DoProjectState to restore them (e.g. renormalize) and
  /// DoCalcConstraintError to measure them; integrators apply the projection
  /// after every accepted step. For a diagram: all leaves that have one.
  virtual bool HasStateProjection() const { return false; }
  /// Projects the continuous state of `context` onto the invariants.
  void ProjectState(Context* context) const;
  /// The largest invariant violation before projection (e.g. max |1 - |q||).
  double CalcConstraintError(const Context& context) const;

  // --- For the framework --------------------------------------------------------
  /// Set by the diagram that takes ownership.
  void set_parent(const System* parent) { parent_ = parent; }
  /// The builder a system was added to (identity only, never dereferenced).
  const void* get_builder_token() const { return builder_token_; }
  void set_builder_token(const void* token) { builder_token_ = token; }
  /// Throws unless `context` was made by this system.
  void ValidateContext(const Context& context) const {
    if (&context.get_system() != this) ThrowWrongContext(context);
  }

 protected:
  System() = default;
  InputPort& AddInputPort(std::string name, PortDataType type, int size,
                          std::unique_ptr<AbstractValue> model);
  OutputPort& AddOutputPort(std::unique_ptr<OutputPort> port);
  /// Checks a new port's name is unique among this system's ports of that direction.
  void CheckNewPortName(const std::string& name, bool input) const;
  virtual void DoCalcTimeDerivatives(const Context& context, ContinuousState* derivatives) const;
  virtual void DoForcedPublish(const Context& context) const;
  virtual void DoProjectState(Context* context) const;
  virtual double DoCalcConstraintError(const Context& context) const;
  /// "(ports: u, y)" style list for error messages.
  std::string ListPorts(bool input) const;

 private:
  [[noreturn]] void ThrowNoSuchPort(int index, bool input) const;
  [[noreturn]] void ThrowWrongContext(const Context& context) const;

  std::string name_;
  const System* parent_ = nullptr;
  const void* builder_token_ = nullptr;
  std::vector<std::unique_ptr<InputPort>> inputs_;
  std::vector<std::unique_ptr<OutputPort>> outputs_;
};

}  // namespace spinner::systems
