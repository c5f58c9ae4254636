#include "examples/support/replay_tap.h"

#include <cmath>
#include <stdexcept>
#include <string>
#include <utility>

namespace spinner::examples {

ReplayTap::ReplayTap(double period_s, double offset_s, std::function<void(double)> on_sample)
    : on_sample_(std::move(on_sample)) {
  if (!(std::isfinite(period_s) && period_s > 0.0)) {
    throw std::invalid_argument("ReplayTap: the period must be finite and > 0, got " + std::to_string(period_s));
  }
  if (!(std::isfinite(offset_s) && offset_s >= 0.0)) {
    throw std::invalid_argument("ReplayTap: the offset must be finite and >= 0, got " + std::to_string(offset_s));
  }
  if (!on_sample_) throw std::invalid_argument("ReplayTap: an empty function");
  DeclarePeriodicPublishEvent(period_s, offset_s, &ReplayTap::Publish);
}

void ReplayTap::Publish(const systems::Context& context) const { on_sample_(context.get_time()); }

}  // namespace spinner::examples
