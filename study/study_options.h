#pragma once

/// @file
/// The command line every study executable `spinner-<study>` shares, and its main().
///
///   spinner-<study> [--config FILE.yaml]... [--set key.path=value]... [--seed N] [--out DIR]
///                   [--quiet] [--help]
///
/// The configuration is the study's built-in defaults, then each --config file in the order
/// given, then each --set in the order given -- wherever they stand on the line, so
/// `--set a=1 --config f.yaml` still lets the --set win. Every option also takes the
/// `--opt=value` form (`--set=plant.mass=1.2`). `--seed` is an unsigned 64-bit integer
/// (default 1); `--out` defaults to `out/<name>`; `--seed` and `--out` may appear once.
/// `--help`/`-h` anywhere wins over every other option and error.
///
/// Errors in the command line throw UsageError, errors in the configuration ConfigError; both
/// have one-line messages naming the option or key.
///
/// RunStudy is the whole main() of a study:
///
///   int main(int argc, char** argv) {
///     return RunStudy(argc, argv, kSpec, [](const StudyOptions& options) {
///       ... build, simulate, write options.out_dir() / "results.json" ...
///       return 0;
///     });
///   }
///
/// It parses; on --help prints Usage() to stdout and returns 0; creates the output directory,
/// checks that it can write there (before anything runs) and removes a results.json an earlier
/// run left in it; writes
/// `effective_config.yaml` (the merged configuration and the seed) into it; runs the body and
/// returns its status. A UsageError or ConfigError -- from parsing or from the body -- prints
/// `spinner-<name>: error: <message>` on stderr and returns 2; any other std::exception from the
/// body prints `spinner-<name>: failed: <message>` and returns 1. Either way, once --out was
/// parsed, a results.json in it is removed: a run that fails leaves none that claims success.
///
/// A study with a config struct (archive.h) hands RunStudy the struct's type and a body that
/// fills the results:
///
///   void Run(const StudyOptions& options, const TrackConfig& config, Results* results);
///   int main(int argc, char** argv) { return RunStudy(argc, argv, Spec(), Run); }
///
/// Then, before the output directory is touched, every key of the configuration is read and
/// checked by TrackConfig::Serialize (used by the chosen options or not); --help lists each
/// key's range after the defaults; and results.json is written (atomically) only when the body
/// returns.

#include <cstdint>
#include <filesystem>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "spinner/study/archive.h"
#include "spinner/study/config.h"
#include "spinner/study/results.h"

namespace spinner::study {

/// A malformed command line. The message is one line and names the option.
class UsageError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// What a study declares about itself.
struct StudySpec {
  std::string name;           ///< `lemniscate` -> executable `spinner-lemniscate`, `out/lemniscate`
  std::string description;    ///< one paragraph for --help
  std::string defaults_yaml;  ///< every config key with its default (see config.h)
};

class StudyOptions {
 public:
  /// Parses the command line (argv[0] is skipped) and builds the configuration.
  /// If help_requested(), nothing else has been validated and config() holds the defaults.
  /// `out_dir`, if given, receives the output directory once the command line is valid, before
  /// the configuration files are read. @throws UsageError, ConfigError
  static StudyOptions Parse(int argc, const char* const* argv, const StudySpec& spec,
                            std::filesystem::path* out_dir = nullptr);

  /// The --help text: synopsis, description, options (with an example of --set on a key of
  /// the defaults), the defaults YAML verbatim, and -- given a schema's entries -- the checks of
  /// every key.
  static std::string Usage(const StudySpec& spec,
                           const std::vector<Archive::Entry>& checks = {});

  const std::string& name() const { return name_; }
  const Config& config() const { return config_; }
  std::uint64_t seed() const { return seed_; }
  const std::filesystem::path& out_dir() const { return out_dir_; }
  bool quiet() const { return quiet_; }
  bool help_requested() const { return help_; }
  /// The arguments as given, for the record (effective_config.yaml).
  const std::vector<std::string>& arguments() const { return arguments_; }

  /// Creates out_dir() (and parents) if needed and returns it.
  /// @throws UsageError if it cannot be created.
  const std::filesystem::path& EnsureOutDir() const;

  /// EnsureOutDir(), then checks that a file can be written there and removes the
  /// results.json of an earlier run. @throws UsageError naming --out and the reason.
  const std::filesystem::path& PrepareOutDir() const;

 private:
  StudyOptions() = default;

  std::string name_;
  Config config_;
  std::uint64_t seed_ = 1;
  std::filesystem::path out_dir_;
  bool quiet_ = false;
  bool help_ = false;
  std::vector<std::string> arguments_;
};

/// The main() of a study; see the file comment. Returns the process exit status.
int RunStudy(int argc, const char* const* argv, const StudySpec& spec,
             const std::function<int(const StudyOptions&)>& body);

namespace internal {
int RunStudyWithSchema(int argc, const char* const* argv, const StudySpec& spec,
                       const std::function<void(Archive*)>& schema,
                       const std::function<void(const StudyOptions&, Results*)>& body);
}  // namespace internal

/// The main() of a study whose configuration is T (T::Serialize(Archive*)); see the file comment.
template <class T>
int RunStudy(int argc, const char* const* argv, const StudySpec& spec,
             void (*body)(const StudyOptions&, const T&, Results*)) {
  T config{};
  return internal::RunStudyWithSchema(
      argc, argv, spec, [&config](Archive* archive) { config.Serialize(archive); },
      [&config, body](const StudyOptions& options, Results* results) {
        body(options, config, results);
      });
}

}  // namespace spinner::study
