#pragma once

/// @file
/// The tables of a sweep, gathered from its case folders (sweep_runner.h's layout):
///
/// - `OUT/sweep.csv`: one row per case -- case, cell, draw, seed, repeat, each swept key's value
///   (a vector key also as `|key|`, its norm), status (`ok`, `exit 3`, `signal 11 (...)`,
///   `no results.json`, `not run`), wall_s, rank, host, each figure, dir and the command that
///   reruns the case alone.
/// - `OUT/summary.json`: per grid cell, for each figure over the cell's finished cases with a
///   value: count, mean, median, p05, p95, min, max and the worst case (max, or min where the
///   figure says so) with its folder; the cell's failed cases with status and stderr tail; and,
///   per figure and drawn key, `spearman` (rank correlation of the key with the figure) and
///   `worst_rank` (the mean rank, 0..1, of the key's values among the worst tenth of the cases:
///   near 0 or 1 when the worst cases share low or high values, 0.5 when they do not).
/// - `OUT/results.json`: the sweep's own record (cases, ok, failed, wall times) and the
///   figures list tools/plot_study.py draws: each figure's CDF (`cdf_<figure>.png`) and each
///   figure against each swept numeric key (`<figure>_vs_<key>.png`).
///
/// Figures are read from each case's results.json (sweep_spec.h's paths); a finished case whose
/// results.json lacks a figure has an empty cell there.

#include <filesystem>
#include <string>
#include <vector>

#include "spinner/study/sweep/sweep_runner.h"
#include "spinner/study/sweep/sweep_spec.h"

namespace spinner::study::sweep {

struct SweepTotals {
  int cases = 0, finished = 0, ok = 0, failed = 0, not_run = 0;
};

/// Writes the three files. `stats` (of the run that just ended, or null) adds its wall time.
/// @throws SweepError if a file cannot be written or a case record is unreadable.
SweepTotals WriteSweepTables(const SweepSpec& spec, const std::vector<SweepCase>& cases,
                             const std::filesystem::path& out_dir, const std::string& executable,
                             const SweepRunStats* stats);

/// Spearman's rank correlation of two samples of equal size (average ranks for ties); NaN for
/// fewer than 3 pairs or a constant sample.
double SpearmanCorrelation(const std::vector<double>& x, const std::vector<double>& y);

}  // namespace spinner::study::sweep
