#pragma once
/// @file
/// Constant: a vector source whose value is a numeric parameter.
///
/// @verbatim
///   +----------+
///   | Constant |--> y [n]   the value (units of the value)
///   +----------+
/// @endverbatim
///
/// No inputs. The output depends on nothing but the parameter
/// (OutputDependence::kStateOnly), so a Constant never closes an algebraic
/// loop. The value given to the constructor is the default; one context may
/// change it with set_value() without touching the (immutable) system.

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class Constant final : public LeafSystem {
 public:
  /// y = value, of size value.size() (>= 1). Throws std::invalid_argument if
  /// the value is empty or not finite.
  explicit Constant(const Eigen::VectorXd& value);

  int size() const { return size_; }
  /// The value in `context` (this system's own context).
  const Eigen::VectorXd& get_value(const Context& context) const;
  /// Sets the value in `context`; throws if the size differs or it is not finite.
  void set_value(Context* context, const Eigen::VectorXd& value) const;

 private:
  void CalcOutput(const Context& context, Eigen::VectorXd* y) const;
  int size_;
};

}  // namespace spinner::systems
