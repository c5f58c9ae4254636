#pragma once
/// @file
/// What a port carries.

#include <string>

#include "spinner/systems/framework/abstract_value.h"

namespace spinner::systems {

enum class PortDataType {
  kVector,    ///< an Eigen::VectorXd of fixed size
  kAbstract,  ///< any C++ type, held in a Value<T>
};

/// Which values an output port's Calc reads; declared so that DiagramBuilder
/// can find algebraic loops. Coarse on purpose: all inputs, or none.
enum class OutputDependence {
  kInputsAndState,  ///< direct feedthrough: may read any input (the default)
  kStateOnly,       ///< reads only time, state and parameters
};

/// "vector[3]" or "abstract <type>", for error messages.
inline std::string DescribePortType(PortDataType type, int size, const AbstractValue& model) {
  if (type == PortDataType::kVector) return "vector[" + std::to_string(size) + "]";
  return "abstract " + model.type_name();
}

}  // namespace spinner::systems
