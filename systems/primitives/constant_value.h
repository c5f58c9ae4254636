#pragma once
/// @file
/// ConstantValue<T>: a source of one fixed value of any copyable type T
/// (an abstract output port).
///
/// @verbatim
///   +------------------+
///   | ConstantValue<T> |--> y (abstract T)   the value
///   +------------------+
/// @endverbatim
///
/// No inputs; the output depends on nothing (OutputDependence::kStateOnly).
/// For vectors use Constant, whose value is a vector port and a parameter.

#include <utility>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

template <class T>
class ConstantValue final : public LeafSystem {
 public:
  explicit ConstantValue(T value) : value_(std::move(value)) {
    DeclareAbstractOutputPort("y", &ConstantValue::CalcOutput, value_,
                              OutputDependence::kStateOnly);
  }

  const T& get_value() const { return value_; }

 private:
  // Copy-assignment into the cached value; for containers of unchanged size
  // this reuses the cache's storage.
  void CalcOutput(const Context&, T* y) const { *y = value_; }
  T value_;
};

}  // namespace spinner::systems
