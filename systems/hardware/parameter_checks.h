#pragma once
/// @file
/// The hardware blocks' parameter checks: each throws std::invalid_argument
/// "<Block>: parameter <name> <why>, got <value>", so that a config loader can map the message
/// back to its key.

#include <cmath>
#include <memory>
#include <sstream>
#include <stdexcept>
#include <string>

#include "spinner/systems/hardware/mavlink_link.h"

namespace spinner::systems::hardware::internal {

[[noreturn]] inline void Invalid(const char* block, const char* name, const std::string& why, double value) {
  std::ostringstream os;
  os << block << ": parameter " << name << " " << why << ", got " << value;
  throw std::invalid_argument(os.str());
}

/// rate_hz (or the parameter `name`) finite and positive.
inline void CheckRate(const char* block, const char* name, double rate_hz) {
  if (!(std::isfinite(rate_hz) && rate_hz > 0.0)) Invalid(block, name, "must be finite and positive", rate_hz);
}

inline void CheckLink(const char* block, const std::shared_ptr<MavlinkLink>& link) {
  if (link == nullptr) throw std::invalid_argument(std::string(block) + ": parameter link must not be null");
}

}  // namespace spinner::systems::hardware::internal
