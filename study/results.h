#pragma once

/// @file
/// Results: the `results.json` of a study run.
///
/// Keys are dotted paths; intermediate objects are created on demand, so
///   results.Set("hover.yaw_rate_rad_s", 9.3);  results.Set("trials", 3);
/// writes {"study": ..., "seed": ..., "hover": {"yaw_rate_rad_s": 9.3}, "trials": 3}.
/// Keys keep the order in which they were first set; `study` and `seed` come first and are
/// given to Write(), so they are reserved.
///
/// JSON has no NaN or infinity: a non-finite value throws std::invalid_argument naming the key
/// (`results key 'rms_error_m' is NaN ...`) at the Set() that tried to store it. Setting a
/// path through a key that holds a value (`a` = 1, then `a.b`), appending to a non-array, or a
/// malformed path (`a..b`) throws std::logic_error. Setting an existing leaf replaces it.
///
/// Figures: AddFigure() appends to the `figures` array that tools/plot_study.py draws instead of
/// its default one-plot-per-CSV.
///
/// Write() writes `dir/results.json` atomically (a temporary file renamed over it), so a reader
/// never sees half a file. nlohmann/json is only forward-declared here.

#include <cstdint>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <nlohmann/json_fwd.hpp>

namespace spinner::study {

/// One entry of `figures`; see tools/plot_study.py.
///
/// `kind` says how the columns are drawn:
/// * "line" (the default): each y column against the x column;
/// * "xy": y lists columns in pairs [x1, y1, x2, y2, ...]; each pair is one trace in the plane
///   (e.g. a reference and a flown path), drawn with equal axis scaling. Rows with NaN (an empty
///   cell) in a pair are skipped, so traces of different lengths can share a CSV. x is ignored;
/// * "map": as "xy", but the first pair is a point cloud (a map's top view), drawn as small
///   grey dots under the other pairs' traces;
/// * "violin": each y column is one distribution (e.g. the error of one trial), drawn as a
///   violin with the mean as a white point and +/-1 standard deviation as a black bar. x is
///   ignored; NaN values are skipped.
/// * "scatter": each y column against the x column as points (a sweep's figure against a key);
/// * "cdf": each y column's empirical distribution function (a sweep's figure over its cases).
/// A results.json figure entry without "kind" is a "line" figure.
struct FigureSpec {
  std::string file;            ///< output name, `*.png`, written next to results.json
  std::string csv;             ///< data file in the same directory
  std::string x = "t";         ///< x column ("line" only; ignored by "xy" and "violin")
  std::vector<std::string> y;  ///< y columns (at least one; "xy": an even number, in pairs)
  std::string title;           ///< "" -> the study name
  std::string xlabel;          ///< "" -> the x column name
  std::string ylabel;          ///< "" -> the y column name(s)
  bool logx = false;
  bool logy = false;
  std::string kind = "line";   ///< "line", "xy", "map", "violin", "scatter" or "cdf"; see above
};

class Results {
 public:
  Results();
  Results(const Results& other);
  Results& operator=(const Results& other);
  Results(Results&&) noexcept;             ///< leaves `other` only assignable or destructible
  Results& operator=(Results&&) noexcept;
  ~Results();

  void Set(std::string_view path, double value);
  void Set(std::string_view path, bool value);
  void Set(std::string_view path, std::string_view value);
  void Set(std::string_view path, const char* value) { Set(path, std::string_view(value)); }
  template <typename Int,
            std::enable_if_t<std::is_integral_v<Int> && !std::is_same_v<Int, bool>, int> = 0>
  void Set(std::string_view path, Int value) {
    if constexpr (std::is_signed_v<Int>) {
      SetInteger(path, static_cast<std::int64_t>(value));
    } else {
      SetUnsigned(path, static_cast<std::uint64_t>(value));
    }
  }
  void Set(std::string_view path, const std::vector<double>& values);
  void Set(std::string_view path, const std::vector<std::string>& values);
  /// A nested object: the keys of `object` under `path`.
  void Set(std::string_view path, const Results& object);
  /// JSON null: a figure that does not apply to this run (a ratio without a meaningful
  /// denominator, a goal that a shortened run cannot assess).
  void SetNull(std::string_view path);
  /// The value, or null if there is none.
  void Set(std::string_view path, const std::optional<double>& value);
  void Set(std::string_view path, const std::optional<bool>& value);
  /// `value` at the object path `keys`, each taken literally (keys that hold dots: "0.1",
  /// "spinning_9.3").
  void SetAt(const std::vector<std::string>& keys, double value);

  /// Appends to the array at `path`, creating it if needed.
  void Append(std::string_view path, double value);
  void Append(std::string_view path, const Results& object);

  /// Appends to `figures`. @throws std::invalid_argument naming the figure's file if file is
  /// not a plain `*.png` name, csv or y is empty, x is empty for a "line" figure, kind is not
  /// "line", "xy" or "violin", or an "xy" figure has an odd number of y columns.
  void AddFigure(const FigureSpec& figure);

  bool Has(std::string_view path) const;

  /// The document so far (without `study` and `seed`).
  const nlohmann::ordered_json& json() const { return *json_; }

  /// The text Write() would write: pretty-printed, `study` and `seed` first.
  std::string Dump(std::string_view study, std::uint64_t seed) const;

  /// Writes `dir/results.json` atomically, creating `dir` if needed; returns the file's path.
  /// @throws std::runtime_error naming the file if it cannot be written.
  std::filesystem::path Write(const std::filesystem::path& dir, std::string_view study,
                              std::uint64_t seed) const;

 private:
  void SetInteger(std::string_view path, std::int64_t value);
  void SetUnsigned(std::string_view path, std::uint64_t value);
  void Put(std::string_view path, nlohmann::ordered_json value);
  void AppendJson(std::string_view path, nlohmann::ordered_json value);
  nlohmann::ordered_json& Slot(std::string_view path);
  nlohmann::ordered_json& Slot(const std::vector<std::string>& parts, std::string_view path);

  std::unique_ptr<nlohmann::ordered_json> json_;
};

}  // namespace spinner::study
