#pragma once
/// @file
/// ReplayTap: a block with no ports whose periodic publish calls a function with the time --
/// how a diagram run by the RealtimeExecutor (spinner-fly) samples its replay (a StackReplay)
/// on the loop thread, between events, where the Simulator's studies use its monitor.
///
/// @code
///   [ReplayTap]   no inputs, no outputs; publish at offset + k period: on_sample(t)
/// @endcode
/// The function must be short and must not block (the loop thread's budget); it must outlive
/// the block's runs.

#include <functional>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::examples {

class ReplayTap final : public systems::LeafSystem {
 public:
  /// @throws std::invalid_argument unless period_s is finite and > 0 and offset_s >= 0, or
  /// for an empty function.
  ReplayTap(double period_s, double offset_s, std::function<void(double t)> on_sample);

 private:
  void Publish(const systems::Context& context) const;
  std::function<void(double)> on_sample_;
};

}  // namespace spinner::examples
