#pragma once

/// @file
/// Archive: a study's configuration bound to the fields of its config struct, declaratively,
/// in the manner of Drake's `Serialize(Archive*)`. The struct lists its fields once, each with
/// its key and its physical range:
///
/// @code
///   struct OscillatorConfig {
///     double mass_kg = 1.0;
///     int trials = 3;
///     std::string integrator;
///     Eigen::Vector3d start_m;
///     void Serialize(study::Archive* a) {
///       a->Visit("plant.mass_kg", &mass_kg, study::Positive(1e3));
///       a->Visit("study.trials", &trials, study::Between(1, 100));
///       a->Visit("study.integrator", &integrator, study::OneOf({"rk4", "euler"}));
///       a->Visit("study.start_m", &start_m, study::Between(-1e3, 1e3));
///       a->Require("study.trials", trials <= 10 || integrator == "rk4", "...");
///     }
///   };
///   const OscillatorConfig c = study::Read<OscillatorConfig>(config);
/// @endcode
///
/// Reading, the checks, the messages, the check that every key of the defaults is listed and
/// the `--help` listing of the ranges all follow from that one function. Each Visit reads its
/// key at once (so a Require after it sees the value) and throws ConfigError, one line naming
/// the key and where its value came from:
///   `--set plant.mass_kg=-1: invalid value for config key 'plant.mass_kg': must be in
///    (0, 1000], got -1`
/// Every key is checked whether or not the study's options use it.
///
/// Keys that a library loader reads into its own struct (the vehicle, the flight stack) are
/// listed with Check(): the same range, no field.
///
/// Program errors are std::logic_error: a key that is not in the defaults, or of another type
/// than the field (an integer field on a number key), a key visited twice, a range with
/// lo > hi, and -- from Finish(), which Read() calls -- a key of the defaults that no Visit or
/// Check listed ("every value gets its range").

#include <cstddef>
#include <functional>
#include <limits>
#include <set>
#include <string>
#include <string_view>
#include <vector>

#include <Eigen/Core>

#include "spinner/study/config.h"

namespace spinner::study {

/// An interval of finite numbers, each end open or closed.
struct Range {
  double lo = -std::numeric_limits<double>::max();
  double hi = std::numeric_limits<double>::max();
  bool lo_open = false;
  bool hi_open = false;

  bool Contains(double v) const;
  /// "(0, 100]", "[1, 65535]".
  std::string ToString() const;
};

/// (0, max]: a quantity that must be positive, up to its physical limit.
Range Positive(double max);
/// [0, max].
Range NonNegative(double max);
/// [lo, hi].
Range Between(double lo, double hi);
/// (lo, hi].
Range Above(double lo, double hi);

/// How many numbers a sequence holds: min..max, in whole groups of `multiple`.
struct Length {
  std::size_t min = 0;
  std::size_t max = std::numeric_limits<std::size_t>::max();
  std::size_t multiple = 1;

  bool Contains(std::size_t n) const;
  /// "3 numbers", "1 to 8 numbers", "triples of numbers, 2 to 100 of them".
  std::string ToString() const;
};

Length Exactly(std::size_t n);
Length Lengths(std::size_t min, std::size_t max);
/// Groups of `size` numbers (x, y, z triples: 3), min..max groups.
Length Groups(std::size_t size, std::size_t min, std::size_t max);

/// A string that must be one of `names`.
struct OneOf {
  OneOf(std::vector<std::string> names);  // NOLINT: implicit, for OneOf({"a", "b"})
  std::vector<std::string> names;
};

/// A free-text value with its own check: `problem` returns why the text is not acceptable, or
/// "" if it is; `what` describes what is accepted, for --help ("a numeric IPv4 or IPv6 address").
struct TextRule {
  std::string what;
  std::function<std::string(const std::string&)> problem;
};

/// A numeric IPv4 or IPv6 address (what a UDP socket binds or sends to).
TextRule IpAddress();
/// `bytes` bytes as 2 * bytes hex digits, or the empty string if `empty_ok`.
TextRule HexBytes(std::size_t bytes, bool empty_ok);

class Archive {
 public:
  /// Reads from `config` (a whole study's configuration, or a Sub() view).
  explicit Archive(const Config& config);

  /// The keys below `prefix`, by their paths relative to it (`a->Sub("study").Visit("trials",
  /// ...)` visits `study.trials`). What it visits counts for this archive's Finish() and
  /// entries(); messages name the full keys.
  Archive Sub(std::string_view prefix);

  void Visit(std::string_view key, double* field, const Range& range);
  void Visit(std::string_view key, int* field, const Range& range);
  void Visit(std::string_view key, bool* field);
  void Visit(std::string_view key, std::string* field, const OneOf& names);
  void Visit(std::string_view key, std::string* field, const TextRule& rule);
  /// Every element in `range`, the count in `length`.
  void Visit(std::string_view key, std::vector<double>* field, const Range& range,
             const Length& length);
  /// N numbers, each in `range`.
  template <int N>
  void Visit(std::string_view key, Eigen::Matrix<double, N, 1>* field, const Range& range) {
    std::vector<double> v;
    Visit(key, &v, range, Exactly(N));
    for (int i = 0; i < N; ++i) (*field)[i] = v[static_cast<std::size_t>(i)];
  }

  /// The same checks for a key that another loader reads into its own struct.
  void Check(std::string_view key, const Range& range);
  void Check(std::string_view key, const Range& range, const Length& length);
  void Check(std::string_view key, const OneOf& names);
  void Check(std::string_view key);  ///< a bool

  /// A relation between fields already visited: if !ok, throws ConfigError on the first of
  /// `keys` whose value the user set (a file or a --set), or on the first key if all hold
  /// their defaults, with `why`. Listed in --help.
  void Require(std::string_view key, bool ok, std::string_view why);
  void Require(const std::vector<std::string>& keys, bool ok, std::string_view why);

  /// A library's own check of the fields visited (a block's `Validate...Params`; `what` names
  /// it for --help): if `check` throws std::invalid_argument, throws ConfigError with its
  /// message on `keys` as Require does.
  void RequireValid(const std::vector<std::string>& keys, std::string_view what,
                    const std::function<void()>& check);

  /// Runs a library loader that reads `subtrees` of the configuration itself (and checks
  /// relations between their keys). If it throws a ConfigError on a key that holds its
  /// default while the user set another key of `subtrees`, the error names the first such key
  /// instead: `--set spinner.airframe.mass_kg=5: invalid value for config key
  /// 'spinner.airframe.mass_kg': with it, config key 'spinner.motors.max_rpm' (its default) is
  /// below the hover speed 34143 rpm`.
  void Load(const std::vector<std::string>& subtrees, const std::function<void()>& load);

  /// Throws std::logic_error naming the first key of the configuration that was not visited.
  void Finish() const;

  const Config& config() const { return config_; }

  /// What was visited, in order, for --help: {full key, "a number in (0, 100]", ...}; rules
  /// have the key of their first argument and the text "rule: <why>".
  struct Entry {
    std::string key;
    std::string what;
  };
  const std::vector<Entry>& entries() const { return root_ != nullptr ? root_->entries_ : entries_; }

 private:
  Archive(Archive* root, Config config);
  Archive& Root() { return root_ != nullptr ? *root_ : *this; }

  void Mark(std::string_view key, std::string what);
  std::string FullKey(std::string_view key) const;
  [[noreturn]] void Invalid(std::string_view key, const std::string& why) const;
  // On the first of `keys` the user set, else the first.
  [[noreturn]] void Blame(const std::vector<std::string>& keys, const std::string& why) const;
  void CheckNumber(std::string_view key, double value, const Range& range) const;

  Config config_;
  Archive* root_ = nullptr;        // a Sub() archive records in its root's visited_ and entries_
  std::set<std::string> visited_;  // full keys
  std::vector<Entry> entries_;
};

/// A default-constructed T filled in by T::Serialize(&archive) from `config`, every key
/// checked. @throws ConfigError naming the key; std::logic_error for a schema that misses a key.
template <class T>
T Read(const Config& config) {
  T value{};
  Archive archive(config);
  value.Serialize(&archive);
  archive.Finish();
  return value;
}

}  // namespace spinner::study
