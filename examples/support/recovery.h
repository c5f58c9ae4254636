#pragma once
/// @file
/// How a sampled deviation d(t) >= 0 (spinner-gust: |p - p_hover|) recovers after a
/// disturbance that starts at `onset_s`. Over the samples with t >= onset_s (less 1e-9):
///
///   recovered    d stays below `threshold` from some sample on to the end of the record, and
///                has stayed there at least `hold_s` before the end -- or d never reaches the
///                threshold after the onset;
///   recovery_s   from the onset to the first sample below the threshold for good: the last
///                sample at or above it plus `sample_s` (0 if d never reached it); if not
///                recovered, the rest of the record, t_end - onset_s;
///   late_mean    the mean of d over the samples in the last `late_window_s` of the record
///                (t >= end_s - late_window_s, less 1e-9).
///
/// @throws std::invalid_argument if t and d differ in size or are empty.

#include <vector>

namespace spinner::examples {

struct Recovery {
  bool recovered = false;
  double recovery_s = 0.0;
  double late_mean = 0.0;
};

Recovery CalcRecovery(const std::vector<double>& t, const std::vector<double>& d, double onset_s,
                      double threshold, double hold_s, double sample_s, double end_s, double late_window_s);

}  // namespace spinner::examples
