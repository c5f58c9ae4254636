#pragma once
/// @file
/// Witness functions: scalar functions g(t, x) of a leaf's context whose zero
/// crossings are events (an impact, a switch). The integrator locates each
/// crossing within a step — CVODE and ARKODE with their own root finding, the
/// fixed-step methods on the step's cubic Hermite interpolant — and stops
/// there; the Simulator then runs the witness's handler as an unrestricted
/// update at the crossing time and restarts the integrator.

#include <functional>
#include <string>

#include "spinner/systems/framework/event.h"

namespace spinner::systems {

enum class WitnessDirection {
  kRising,   ///< g goes from negative to >= 0
  kFalling,  ///< g goes from positive to <= 0
  kBoth,
};

struct WitnessFunction {
  std::string name;
  WitnessDirection direction = WitnessDirection::kBoth;
  std::function<double(const Context&)> calc;
  UnrestrictedUpdateHandler handler;
  /// True if going from g0 to g1 is a crossing this witness triggers on.
  bool Triggers(double g0, double g1) const {
    const bool rising = g0 < 0.0 && g1 >= 0.0;
    const bool falling = g0 > 0.0 && g1 <= 0.0;
    switch (direction) {
      case WitnessDirection::kRising: return rising;
      case WitnessDirection::kFalling: return falling;
      case WitnessDirection::kBoth: return rising || falling;
    }
    return false;
  }
};

}  // namespace spinner::systems
