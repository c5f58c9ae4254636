#include "examples/support/spin_up.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace spinner::examples {

SpinUp CalcSpinUp(const std::vector<double>& t, const std::vector<double>& r, const std::vector<double>& z,
                  double end_s, double window_s, double fraction, double lift_off_m) {
  if (t.size() != r.size() || t.size() != z.size()) throw std::invalid_argument("CalcSpinUp: sizes differ");
  SpinUp s;
  double sum = 0, sum2 = 0;
  int count = 0;
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (t[k] < end_s - window_s - 1e-9) continue;
    sum += r[k];
    sum2 += r[k] * r[k];
    ++count;
  }
  if (count == 0) throw std::invalid_argument("CalcSpinUp: no sample in the steady window");
  s.steady_rad_s = sum / count;
  s.steady_std = std::sqrt(std::max(0.0, sum2 / count - s.steady_rad_s * s.steady_rad_s));
  s.takeoff_s = s.spin_up_s = std::numeric_limits<double>::quiet_NaN();
  for (std::size_t k = 0; k < t.size(); ++k) {
    if (std::isnan(s.takeoff_s) && z[k] > lift_off_m) s.takeoff_s = t[k];
    if (!std::isnan(s.takeoff_s) && r[k] >= fraction * s.steady_rad_s) {
      s.spin_up_s = t[k] - s.takeoff_s;
      break;
    }
  }
  return s;
}

}  // namespace spinner::examples
