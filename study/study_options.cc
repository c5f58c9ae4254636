#include "spinner/study/study_options.h"

#include <charconv>
#include <fstream>
#include <iostream>
#include <optional>
#include <system_error>
#include <utility>

#include <unistd.h>

#include "spinner/study/suggest.h"

namespace spinner::study {
namespace {

bool StartsWith(std::string_view text, std::string_view prefix) {
  return text.substr(0, prefix.size()) == prefix;
}

std::string OneLine(std::string text) {
  for (char& c : text) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return text;
}

// For the record in effective_config.yaml: quote what a POSIX shell would split or expand.
std::string ShellQuote(const std::string& arg) {
  const bool plain = !arg.empty() && arg.find_first_not_of(
                                         "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                         "0123456789_-+=.,/:@%") == std::string::npos;
  if (plain) return arg;
  std::string out = "'";
  for (const char c : arg) {
    if (c == '\'') {
      out += "'\\''";
    } else {
      out += c;
    }
  }
  return out + "'";
}

struct SetOption {
  std::string path;
  std::string value;
  std::string origin;  // "--set k=v" as the user wrote it
};

}  // namespace

StudyOptions StudyOptions::Parse(int argc, const char* const* argv, const StudySpec& spec,
                                 std::filesystem::path* out_dir) {
  StudyOptions options;
  options.name_ = spec.name;
  options.out_dir_ = std::filesystem::path("out") / spec.name;
  options.config_ = Config::FromDefaults(spec.defaults_yaml);

  std::vector<std::string> config_files;
  std::vector<SetOption> sets;
  std::optional<std::string> error;  // the first one; --help anywhere still wins
  const auto fail = [&error](std::string message) {
    if (!error) error = std::move(message);
  };
  bool seed_given = false;
  bool out_given = false;

  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    options.arguments_.push_back(arg);
    std::string name = arg;
    std::optional<std::string> inline_value;
    if (StartsWith(arg, "--")) {
      const std::size_t eq = arg.find('=');
      if (eq != std::string::npos) {
        name = arg.substr(0, eq);
        inline_value = arg.substr(eq + 1);
      }
    }
    // The option's argument: `--opt=value` or the next word (unless that is an option).
    const auto value_of = [&](const char* metavar) -> std::optional<std::string> {
      if (inline_value) return inline_value;
      if (i + 1 < argc && !StartsWith(argv[i + 1], "--")) {
        options.arguments_.emplace_back(argv[++i]);
        return options.arguments_.back();
      }
      fail(name + ": missing argument " + metavar);
      return std::nullopt;
    };

    if (name == "--help" || name == "-h") {
      options.help_ = true;
    } else if (name == "--config") {
      if (const auto file = value_of("FILE.yaml")) {
        if (file->empty()) fail("--config: empty file name");
        config_files.push_back(*file);
      }
    } else if (name == "--set") {
      if (const auto text = value_of("key.path=value")) {
        const std::size_t eq = text->find('=');
        if (eq == std::string::npos || eq == 0) {
          fail("--set " + *text + ": expected key.path=value");
        } else {
          sets.push_back({text->substr(0, eq), text->substr(eq + 1), "--set " + *text});
        }
      }
    } else if (name == "--seed") {
      if (const auto text = value_of("N")) {
        std::uint64_t seed = 0;
        const char* const end = text->data() + text->size();
        const auto [ptr, ec] = std::from_chars(text->data(), end, seed);
        if (seed_given) {
          fail("--seed given more than once");
        } else if (text->empty() || (*text)[0] == '-' || (*text)[0] == '+' || ptr != end ||
                   (ec != std::errc() && ec != std::errc::result_out_of_range)) {
          fail("--seed " + *text + ": expected a non-negative integer");
        } else if (ec == std::errc::result_out_of_range) {
          fail("--seed " + *text + ": out of range (the seed is an unsigned 64-bit integer)");
        } else {
          options.seed_ = seed;
        }
        seed_given = true;
      }
    } else if (name == "--out") {
      if (const auto dir = value_of("DIR")) {
        if (out_given) {
          fail("--out given more than once");
        } else if (dir->empty()) {
          fail("--out: empty directory name");
        } else {
          options.out_dir_ = *dir;
        }
        out_given = true;
      }
    } else if (name == "--quiet") {
      if (inline_value) fail("--quiet takes no value");
      options.quiet_ = true;
    } else if (StartsWith(arg, "-")) {
      const std::string guess =
          ClosestMatch(name, {"--config", "--set", "--seed", "--out", "--quiet", "--help"});
      fail("unknown option '" + name + "'" +
           (guess.empty() ? std::string() : "; did you mean '" + guess + "'?"));
    } else {
      fail("unexpected argument '" + arg + "' (options start with --)");
    }
  }

  if (options.help_) return options;
  if (error) throw UsageError(*error);
  if (out_dir != nullptr) *out_dir = options.out_dir_;
  for (const std::string& file : config_files) options.config_.MergeFile(file);
  for (const SetOption& set : sets) options.config_.Set(set.path, set.value, set.origin);
  return options;
}

namespace {

// "--set spinner.airframe.mass_kg=1.15", "--set x=[1.0, 2.0]": examples on real keys.
std::string SetExamples(const StudySpec& spec) {
  std::string number, numbers;
  try {
    const Config defaults = Config::FromDefaults(spec.defaults_yaml);
    for (const std::string& path : defaults.LeafPaths()) {
      const std::string_view type = defaults.TypeOf(path);
      if (number.empty() && type == "a number") number = path + "=" + defaults.ValueText(path);
      if (numbers.empty() && type == "a sequence of numbers") {
        numbers = path + "=" + defaults.ValueText(path);
      }
    }
  } catch (const std::logic_error&) {
    // Bad defaults: Parse reports them; the help text does without examples.
  }
  if (number.empty()) return "";
  std::string text = "e.g. --set " + number;
  if (!numbers.empty()) {
    std::string compact;  // "[1.0, 2.0]" -> "[1.0,2.0]": one shell word
    for (const char c : numbers) {
      if (c != ' ') compact += c;
    }
    text += "\n                      or --set " + compact;
  }
  return text;
}

}  // namespace

std::string StudyOptions::Usage(const StudySpec& spec, const std::vector<Archive::Entry>& checks) {
  const std::string program = "spinner-" + spec.name;
  const std::string examples = SetExamples(spec);
  std::string text =
      "usage: " + program +
      " [--config FILE.yaml] [--set key.path=value]... [--seed N] [--out DIR] [--quiet]\n\n";
  if (!spec.description.empty()) text += spec.description + "\n\n";
  text +=
      "options:\n"
      "  --config FILE.yaml  overlay a YAML file on the defaults (repeatable, in order)\n"
      "  --set KEY=VALUE     overlay one value (a key of the defaults below)" +
      (examples.empty() ? std::string() : ";\n                      " + examples) +
      "\n                      repeatable; applied after all --config files, in order\n"
      "  --seed N            random seed, unsigned 64-bit integer (default 1)\n"
      "  --out DIR           output directory (default out/" + spec.name + ")\n"
      "  --quiet             no progress bar\n"
      "  -h, --help          print this help and exit\n\n"
      "defaults (the keys --config and --set may change):\n";
  std::string line;
  for (const char c : spec.defaults_yaml) {
    if (c != '\n') {
      line += c;
      continue;
    }
    text += (line.empty() ? "" : "  ") + line + "\n";
    line.clear();
  }
  if (!line.empty()) text += "  " + line + "\n";
  if (!checks.empty()) {
    text += "\nchecks (every key is checked, whether the chosen options use it or not):\n";
    for (const Archive::Entry& entry : checks) text += "  " + entry.key + ": " + entry.what + "\n";
  }
  return text;
}

const std::filesystem::path& StudyOptions::EnsureOutDir() const {
  std::error_code ec;
  std::filesystem::create_directories(out_dir_, ec);
  if (ec) {
    throw UsageError("cannot create output directory '" + out_dir_.string() + "': " +
                     ec.message());
  }
  if (!std::filesystem::is_directory(out_dir_, ec)) {
    throw UsageError("output directory '" + out_dir_.string() + "' is not a directory");
  }
  return out_dir_;
}

const std::filesystem::path& StudyOptions::PrepareOutDir() const {
  EnsureOutDir();
  const std::filesystem::path probe =
      out_dir_ / (".spinner-write-check." + std::to_string(static_cast<long>(::getpid())));
  {
    std::ofstream out(probe, std::ios::binary | std::ios::trunc);
    out << "x";
    out.close();
    if (!out) {
      std::error_code ec;
      std::filesystem::remove(probe, ec);
      throw UsageError("--out " + out_dir_.string() + ": cannot write into the output directory");
    }
  }
  std::error_code ec;
  std::filesystem::remove(probe, ec);
  std::filesystem::remove(out_dir_ / "results.json", ec);
  if (ec) {
    throw UsageError("--out " + out_dir_.string() + ": cannot remove the results.json of an earlier run: " +
                     ec.message());
  }
  return out_dir_;
}

namespace {

void WriteEffectiveConfig(const StudyOptions& options) {
  const std::filesystem::path file = options.out_dir() / "effective_config.yaml";
  std::string command = "spinner-" + options.name();
  for (const std::string& arg : options.arguments()) command += " " + ShellQuote(arg);
  std::ofstream out(file, std::ios::binary | std::ios::trunc);
  out << "# Effective configuration of spinner-" << options.name()
      << ": the defaults, then --config files, then --set.\n"
      << "# Feed it back with --config to repeat the run.\n"
      << "# command: " << OneLine(command) << "\n"
      << "# seed: " << options.seed() << "\n"
      << options.config().ToYaml();
  out.close();
  if (!out) throw std::runtime_error("cannot write '" + file.string() + "'");
}

// Parse, --help, the schema's checks, the output directory, effective_config.yaml, the body.
int Main(int argc, const char* const* argv, const StudySpec& spec,
         const std::function<void(Archive*)>& schema,
         const std::function<int(const StudyOptions&)>& body) {
  const std::string program = "spinner-" + spec.name;
  const auto report = [&program](const char* kind, const std::string& message) {
    std::cerr << program << ": " << kind << ": " << OneLine(message) << std::endl;
  };
  // Once --out is known, a run that fails removes the results.json an earlier run left there:
  // whatever the folder holds then, nothing in it claims that this run succeeded.
  std::filesystem::path out_dir;
  const auto fail = [&](const char* kind, const std::string& message, int status) {
    std::error_code ec;
    if (!out_dir.empty()) std::filesystem::remove(out_dir / "results.json", ec);
    report(kind, message);
    return status;
  };
  try {
    const StudyOptions options = StudyOptions::Parse(argc, argv, spec, &out_dir);
    if (options.help_requested()) {
      std::vector<Archive::Entry> checks;
      if (schema) {
        Archive archive(options.config());  // the defaults
        schema(&archive);
        checks = archive.entries();
      }
      std::cout << StudyOptions::Usage(spec, checks) << std::flush;
      return 0;
    }
    if (schema) {
      Archive archive(options.config());
      schema(&archive);
      archive.Finish();
    }
    options.PrepareOutDir();
    WriteEffectiveConfig(options);
    return body(options);
  } catch (const UsageError& e) {
    return fail("error", std::string(e.what()) + " (see --help)", 2);
  } catch (const ConfigError& e) {
    return fail("error", e.what(), 2);
  } catch (const std::exception& e) {
    return fail("failed", e.what(), 1);
  } catch (...) {
    return fail("failed", "unknown exception", 1);
  }
}

}  // namespace

int RunStudy(int argc, const char* const* argv, const StudySpec& spec,
             const std::function<int(const StudyOptions&)>& body) {
  return Main(argc, argv, spec, nullptr, body);
}

namespace internal {

int RunStudyWithSchema(int argc, const char* const* argv, const StudySpec& spec,
                       const std::function<void(Archive*)>& schema,
                       const std::function<void(const StudyOptions&, Results*)>& body) {
  return Main(argc, argv, spec, schema, [&](const StudyOptions& options) {
    Results results;
    body(options, &results);
    results.Write(options.out_dir(), options.name(), options.seed());
    return 0;
  });
}

}  // namespace internal

}  // namespace spinner::study
