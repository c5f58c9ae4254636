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

/// Sets `path` {median, p99, max} of `values` (null for an empty sample: no figure).
void SetPercentiles(Results* results, std::string_view path, const std::vector<double>& values);

/// Sets `<prefix>_solve_ms` {median, p99, max, solves} of the solve times `ms` (ms; null for
/// an empty sample), and the
/// real-time figures against the controller's period `period_ms`: `<prefix>_over_period`, how
/// many solves took longer than one period (what a flight on hardware, where a late solve is a
/// lost one, would have lost), and `<prefix>_period_ms`. `<prefix>_over_budget` and
/// `<prefix>_budget_ms` hold the same count and period under their earlier names.
void SetSolveTimeStats(Results* results, std::string_view prefix, const std::vector<double>& ms,
                       double period_ms);

}  // namespace spinner::study
