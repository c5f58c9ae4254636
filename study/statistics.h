#pragma once
/// @file
/// Order statistics the studies report (solve times, errors).

#include <string_view>
#include <vector>

namespace spinner::study {

class Results;

/// The q-quantile (q in [0, 1]) by linear interpolation between order statistics
/// (numpy's default); NaN for an empty sample. @throws std::invalid_argument for q outside
/// [0, 1] or NaN.
double Percentile(std::vector<double> values, double q);

/// Sets `<prefix>_solve_ms` {median, p99, max, solves} of the solve times `ms` (ms), and
/// `<prefix>_over_budget` (how many exceeded `budget_ms`) and `<prefix>_budget_ms`.
void SetSolveTimeStats(Results* results, std::string_view prefix, const std::vector<double>& ms,
                       double budget_ms);

}  // namespace spinner::study
