#include "examples/support/recovery.h"

#include <algorithm>
#include <stdexcept>

namespace spinner::examples {

Recovery CalcRecovery(const std::vector<double>& t, const std::vector<double>& d, double onset_s,
                      double threshold, double hold_s, double sample_s, double end_s, double late_window_s) {
  if (t.size() != d.size() || t.empty()) {
    throw std::invalid_argument("CalcRecovery: t and d must be non-empty and of one size");
  }
  Recovery r;
  double last_above = -1.0, late = 0.0;  // the last sample at or above the threshold
  int late_count = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < onset_s - 1e-9) continue;
    if (d[k] >= threshold) last_above = t[k];
    if (t[k] >= end_s - late_window_s - 1e-9) {
      late += d[k];
      ++late_count;
    }
  }
  r.late_mean = late / std::max(late_count, 1);
  const double end = t.back();
  if (last_above < 0.0) {
    r.recovered = true;  // never left the threshold band
  } else if (end - last_above >= hold_s - 1e-9 && last_above < end) {
    r.recovered = true;
    r.recovery_s = last_above + sample_s - onset_s;
  } else {
    r.recovery_s = end - onset_s;
  }
  return r;
}

}  // namespace spinner::examples
