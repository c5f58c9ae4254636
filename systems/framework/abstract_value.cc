#include "spinner/systems/framework/abstract_value.h"

#include <cxxabi.h>

#include <cstdlib>
#include <stdexcept>

namespace spinner::systems {

std::string NiceTypeName(const std::type_info& info) {
  int status = 0;
  char* demangled = abi::__cxa_demangle(info.name(), nullptr, nullptr, &status);
  std::string name = (status == 0 && demangled != nullptr) ? demangled : info.name();
  std::free(demangled);
  // Eigen's dynamic vector is spelled out in full by the demangler; shorten it.
  const std::string eigen = "Eigen::Matrix<double, -1, 1, 0, -1, 1>";
  for (auto pos = name.find(eigen); pos != std::string::npos; pos = name.find(eigen)) {
    name.replace(pos, eigen.size(), "Eigen::VectorXd");
  }
  return name;
}

void AbstractValue::ThrowTypeMismatch(const std::type_info& requested) const {
  throw std::logic_error("AbstractValue: requested a value of type " + NiceTypeName(requested) +
                         " but the value holds a " + type_name());
}

}  // namespace spinner::systems
