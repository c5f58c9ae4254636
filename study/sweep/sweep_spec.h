#pragma once

/// @file
/// SweepSpec: a sweep file (YAML) -- which study to run over which values of its config keys --
/// and its expansion into cases, each one process with its own arguments.
///
/// @code
///   study: spinner-track              # an executable: a bare name is looked up beside
///                                     # spinner-sweep, then on PATH; a path is taken as given
///                                     # (relative to the sweep file's folder)
///   args: [--config, extra.yaml]      # optional: passed to every case before the --set's
///   set:                              # optional: the same overrides for every case
///     study.trials: 1
///   grid:                             # optional: the cross product of these values
///     study.peak_speed_m_s: [1.0, 2.0]
///     controller.indi.enabled: [true, false]
///   draws:                            # optional: random values, the same on every rerun
///     count: 100
///     seed: 7
///     keys:
///       controller.model_error.mass: {uniform: [0.85, 1.15]}
///       controller.model_error.inertia: {normal: [1.0, 0.1]}      # mean, sigma
///       spinner.motors.time_constant_s: {log_uniform: [0.015, 0.06]}
///       controller.nmpc.exact_hessian: {choice: [true, false]}
///       controller.model_error.com_offset_m: {ball: 0.01, size: 3}  # uniform in a 3-ball
///       sensors.imu.gyro_bias_rad_s: {choice: [-0.0087, 0.0087], size: 3}  # per component
///   seeds: [1, 2, 3]                  # or {from: 1, count: 10}; default [1]; or
///                                     # {from: 1, per_draw: true}: draw d runs with seed 1 + d
///                                     # (its own noise), instead of every draw on every seed
///   repeat: 1                         # runs of each case (e.g. to see timing noise)
///   quiet: true                       # pass --quiet to the study (default true)
///   figures:                          # what to gather from each case's results.json
///     rms_m: rms_error_m.0            # a dotted JSON path; integers index arrays
///     failures: {path: nmpc_failures}
///     best: {path: score, worst: min} # "worst" is the max unless it says min
///     error: problems.hover.{study.method}.0.error   # {key}: the case's value of a key
/// @endcode
///
/// Cases are the product grid cells x draws x seeds x repeats, in that nesting (a cell's cases
/// are contiguous). A case runs `STUDY [--quiet] --out DIR --seed N ARGS --set k=v ...` with
/// the fixed `set` first, then the cell's grid values, then the draw's values: the command line
/// a user would type, so any case can be rerun alone.
///
/// A draw's value of a key depends only on (draws.seed, the draw's number, the key's name): a
/// rerun draws the same values, a key added to the file leaves the others' values unchanged,
/// and raising `count` keeps the earlier draws. Numbers are written in the shortest form that
/// reads back to the same double.
///
/// Errors in the file throw SweepError with a one-line message naming the file, the line and
/// the key (`sweep.yaml:7: draws.keys.mass: unknown distribution 'uniforn'; did you mean
/// 'uniform'?`).

#include <cstdint>
#include <filesystem>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace spinner::study::sweep {

/// A malformed sweep file, or a sweep that cannot run. The message is one line.
class SweepError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How a drawn key's values are distributed. `size` > 0 makes the value a vector of that many
/// components, each drawn independently (uniform, normal, log_uniform, choice), or jointly
/// uniform in the ball of radius `a` (ball).
struct Distribution {
  enum class Kind { kUniform, kNormal, kLogUniform, kChoice, kBall };
  Kind kind = Kind::kUniform;
  double a = 0.0, b = 0.0;            ///< [lo, hi], or (mean, sigma), or (radius, -)
  std::vector<std::string> choices;   ///< choice: each value's text
  int size = 0;                       ///< 0: a scalar
};

/// One gathered figure.
struct FigureSpec {
  std::string name;
  std::string path;        ///< dotted JSON path into results.json, maybe with {key} parts
  bool worst_is_max = true;
};

/// One key's value in a case.
struct Parameter {
  std::string key;
  std::string text;              ///< as passed to --set (`1.05`, `[0.1, 0, 0]`, `true`)
  std::vector<double> numbers;   ///< its numbers, if it is a number or a list of numbers
  bool numeric = false;
};

struct SweepSpec {
  std::filesystem::path file;    ///< where it was read from ("" for text)
  std::string study;
  std::vector<std::string> args;
  std::vector<std::pair<std::string, std::string>> set;
  std::vector<std::pair<std::string, std::vector<std::string>>> grid;
  int draws = 0;                 ///< 0: no draws (one "draw" with no drawn keys)
  std::uint64_t draw_seed = 1;
  std::vector<std::pair<std::string, Distribution>> random;
  std::vector<std::uint64_t> seeds{1};
  bool seed_per_draw = false;    ///< seeds = {seeds[0] + d}: one seed per draw, not crossed
  int repeat = 1;
  bool quiet = true;
  std::vector<FigureSpec> figures;

  /// @throws SweepError naming the file, line and key.
  static SweepSpec Load(const std::filesystem::path& file);
  /// The same from text; `source` names it in messages.
  static SweepSpec Parse(std::string_view yaml, std::string_view source);

  int num_cells() const;
  int num_cases() const;
};

/// One case of a sweep.
struct SweepCase {
  int index = 0;
  std::string id;                  ///< zero-padded index, its folder under cases/
  int cell = 0;                    ///< grid cell (0 without a grid)
  int draw = -1;                   ///< -1 without draws
  std::uint64_t seed = 1;
  int repeat = 0;
  std::vector<Parameter> grid;     ///< the cell's values, in the file's order
  std::vector<Parameter> drawn;    ///< the draw's values, in the file's order

  /// The study's arguments (without the executable): --quiet, --out, --seed, args, --set's.
  std::vector<std::string> Arguments(const SweepSpec& spec, const std::filesystem::path& out_dir) const;
  /// The value of `key` in this case (grid, drawn, or fixed `set`), or nullptr.
  const Parameter* Find(const std::string& key) const;
};

/// All cases, in index order.
std::vector<SweepCase> ExpandCases(const SweepSpec& spec);

/// A grid cell's label: `key=value, key=value` (`all` without a grid).
std::string CellLabel(const SweepSpec& spec, const SweepCase& c);

/// `x` in the shortest form that reads back to the same double.
std::string FormatNumber(double x);

/// Replaces each `{key}` in `path` with the case's value of key. @throws SweepError if a key
/// has no value in the case.
std::string ExpandFigurePath(const std::string& path, const SweepCase& c, const SweepSpec& spec);

}  // namespace spinner::study::sweep
