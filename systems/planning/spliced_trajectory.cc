#include "spinner/systems/planning/spliced_trajectory.h"

#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace spinner::systems::planning {

SplicedTrajectory::SplicedTrajectory(std::shared_ptr<const Trajectory> first) {
  if (first == nullptr) throw std::invalid_argument("SplicedTrajectory: the first trajectory must not be null");
  segments_.push_back(std::move(first));
  starts_.push_back(-std::numeric_limits<double>::infinity());
}

std::shared_ptr<const SplicedTrajectory> SplicedTrajectory::Splice(const std::shared_ptr<const Trajectory>& committed,
                                                                   std::shared_ptr<const Trajectory> next,
                                                                   double splice_time_s, double keep_from_s) {
  if (committed == nullptr || next == nullptr) {
    throw std::invalid_argument("SplicedTrajectory::Splice: committed and next must not be null");
  }
  if (!std::isfinite(splice_time_s) || !std::isfinite(keep_from_s) || keep_from_s > splice_time_s) {
    std::ostringstream os;
    os << "SplicedTrajectory::Splice: need finite keep_from_s <= splice_time_s, got keep_from_s = " << keep_from_s
       << ", splice_time_s = " << splice_time_s;
    throw std::invalid_argument(os.str());
  }
  std::shared_ptr<SplicedTrajectory> out(new SplicedTrajectory());
  if (const auto* spliced = dynamic_cast<const SplicedTrajectory*>(committed.get())) {
    if (splice_time_s <= spliced->starts_.back()) {
      std::ostringstream os;
      os << "SplicedTrajectory::Splice: splice_time_s " << splice_time_s << " is not after the last splice at "
         << spliced->starts_.back();
      throw std::invalid_argument(os.str());
    }
    const std::size_t n = spliced->segments_.size();
    for (std::size_t i = 0; i < n; ++i) {
      const double end = i + 1 < n ? spliced->starts_[i + 1] : std::numeric_limits<double>::infinity();
      if (end <= keep_from_s) continue;  // used only before keep_from_s
      out->segments_.push_back(spliced->segments_[i]);
      out->starts_.push_back(out->starts_.empty() ? -std::numeric_limits<double>::infinity() : spliced->starts_[i]);
    }
  } else {
    out->segments_.push_back(committed);
    out->starts_.push_back(-std::numeric_limits<double>::infinity());
  }
  out->segments_.push_back(std::move(next));
  out->starts_.push_back(splice_time_s);
  return out;
}

FlatOutput SplicedTrajectory::Eval(double t) const {
  if (std::isnan(t)) throw std::invalid_argument("SplicedTrajectory::Eval: t is NaN");
  std::size_t i = segments_.size() - 1;
  while (i > 0 && t < starts_[i]) --i;
  return segments_[i]->Eval(t);
}

}  // namespace spinner::systems::planning
