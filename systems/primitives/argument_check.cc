#include "spinner/systems/primitives/argument_check.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinner::systems::internal {

std::string FormatDouble(double value) {
  std::ostringstream os;
  os.precision(12);
  os << value;
  return os.str();
}

void ThrowUnlessFinite(const std::string& where, const char* what, const Eigen::VectorXd& value) {
  for (Eigen::Index i = 0; i < value.size(); ++i) {
    if (!std::isfinite(value[i])) {
      throw std::invalid_argument(where + ": " + what + "[" + std::to_string(i) +
                                  "] = " + FormatDouble(value[i]) + " is not finite");
    }
  }
}

void ThrowUnlessPositiveSize(const std::string& where, const char* what, int size) {
  if (size < 1) {
    throw std::invalid_argument(where + ": " + what + " must be >= 1, got " + std::to_string(size));
  }
}

}  // namespace spinner::systems::internal
