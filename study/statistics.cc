#include "spinner/study/statistics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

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

void SetPercentiles(Results* results, std::string_view path, const std::vector<double>& values) {
  const std::string p(path);
  for (const auto& [key, q] : {std::pair<const char*, double>{"median", 0.5}, {"p99", 0.99}, {"max", 1.0}}) {
    if (values.empty()) {
      results->SetNull(p + "." + key);
    } else {
      results->Set(p + "." + key, Percentile(values, q));
    }
  }
}

void SetSolveTimeStats(Results* results, std::string_view prefix, const std::vector<double>& ms,
                       double period_ms) {
  const std::string p(prefix);
  SetPercentiles(results, p + "_solve_ms", ms);
  results->Set(p + "_solve_ms.solves", static_cast<double>(ms.size()));
  const double over = static_cast<double>(
      std::count_if(ms.begin(), ms.end(), [period_ms](double t) { return t > period_ms; }));
  results->Set(p + "_over_budget", over);
  results->Set(p + "_budget_ms", period_ms);
  results->Set(p + "_over_period", over);
  results->Set(p + "_period_ms", period_ms);
}

}  // namespace spinner::study
