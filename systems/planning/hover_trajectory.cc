#include "spinner/systems/planning/hover_trajectory.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinner::systems::planning {

HoverTrajectory::HoverTrajectory(const Eigen::Vector3d& position_m) : position_(position_m) {
  if (!position_m.allFinite()) {
    std::ostringstream os;
    os << "HoverTrajectory: position_m must be finite, got (" << position_m.x() << ", "
       << position_m.y() << ", " << position_m.z() << ")";
    throw std::invalid_argument(os.str());
  }
}

FlatOutput HoverTrajectory::Eval(double t) const {
  if (std::isnan(t)) throw std::invalid_argument("HoverTrajectory::Eval: t is NaN");
  FlatOutput out;
  out.position = position_;
  return out;
}

}  // namespace spinner::systems::planning
