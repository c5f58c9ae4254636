#include "spinner/study/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "spinner/study/results.h"

namespace spinner::study {

double Percentile(std::vector<double> v, double q) {
  if (!(q >= 0.0 && q <= 1.0))
    throw std::invalid_argument("Percentile: q is " + std::to_string(q) + "; it must be in [0, 1]");
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  const double pos = q * static_cast<double>(v.size() - 1);
  const size_t lo = static_cast<size_t>(std::floor(pos));
  const size_t hi = std::min(lo + 1, v.size() - 1);
  return v[lo] + (pos - static_cast<double>(lo)) * (v[hi] - v[lo]);
}

void SetSolveTimeStats(Results* results, std::string_view prefix, const std::vector<double>& ms,
                       double budget_ms) {
  const std::string p(prefix);
  results->Set(p + "_solve_ms.median", Percentile(ms, 0.5));
  results->Set(p + "_solve_ms.p99", Percentile(ms, 0.99));
  results->Set(p + "_solve_ms.max", Percentile(ms, 1.0));
  results->Set(p + "_solve_ms.solves", static_cast<double>(ms.size()));
  results->Set(p + "_over_budget",
               static_cast<double>(std::count_if(ms.begin(), ms.end(),
                                                 [budget_ms](double t) { return t > budget_ms; })));
  results->Set(p + "_budget_ms", budget_ms);
}

}  // namespace spinner::study
