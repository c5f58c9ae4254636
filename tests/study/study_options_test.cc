#include "spinner/study/study_options.h"

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "tests/test_utilities/temp_dir.h"

namespace spinner::study {
namespace {

using testing::ReadFile;
using testing::TempDir;

StudySpec Spec() {
  return {"hover", "Hovers and reports the yaw rate.",
          "plant:\n  mass: 1.15  # kg\n  plate_mm: 30\nduration: 10.0\nlabel: run\n"};
}

StudyOptions ParseArgs(std::vector<std::string> args, const StudySpec& spec = Spec()) {
  args.insert(args.begin(), "spinner-hover");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  return StudyOptions::Parse(static_cast<int>(argv.size()), argv.data(), spec);
}

std::string UsageErrorOf(std::vector<std::string> args) {
  try {
    ParseArgs(std::move(args));
  } catch (const UsageError& e) {
    return e.what();
  }
  return "";
}

TEST(StudyOptionsTest, Defaults) {
  const StudyOptions o = ParseArgs({});
  EXPECT_EQ(o.name(), "hover");
  EXPECT_EQ(o.seed(), 1u);
  EXPECT_EQ(o.out_dir(), std::filesystem::path("out/hover"));
  EXPECT_FALSE(o.quiet());
  EXPECT_FALSE(o.help_requested());
  EXPECT_DOUBLE_EQ(o.config().GetDouble("plant.mass"), 1.15);
}

TEST(StudyOptionsTest, AllOptionsInBothForms) {
  const StudyOptions a = ParseArgs({"--seed", "42", "--out", "/tmp/x", "--quiet", "--set",
                                    "plant.mass=2", "--set=duration=3"});
  EXPECT_EQ(a.seed(), 42u);
  EXPECT_EQ(a.out_dir(), std::filesystem::path("/tmp/x"));
  EXPECT_TRUE(a.quiet());
  EXPECT_DOUBLE_EQ(a.config().GetDouble("plant.mass"), 2.0);
  EXPECT_DOUBLE_EQ(a.config().GetDouble("duration"), 3.0);
  const StudyOptions b = ParseArgs({"--seed=18446744073709551615", "--out=rel/dir",
                                    "--set", "label=a=b"});
  EXPECT_EQ(b.seed(), 18446744073709551615u);
  EXPECT_EQ(b.out_dir(), std::filesystem::path("rel/dir"));
  EXPECT_EQ(b.config().GetString("label"), "a=b");  // split at the first '='
}

TEST(StudyOptionsTest, SetWinsOverConfigWhateverTheOrder) {
  const TempDir dir;
  const auto file = dir.Write("c.yaml", "plant:\n  mass: 5\n  plate_mm: 40\n");
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"--set", "plant.mass=7", "--config", file.string()},
           {"--config", file.string(), "--set", "plant.mass=7"},
           {"--set=plant.mass=7", "--config=" + file.string()}}) {
    const StudyOptions o = ParseArgs(args);
    EXPECT_DOUBLE_EQ(o.config().GetDouble("plant.mass"), 7.0);
    EXPECT_EQ(o.config().GetInt("plant.plate_mm"), 40);
  }
  // Several --set of one key: the last wins; several --config: in order.
  const auto second = dir.Write("d.yaml", "plant:\n  plate_mm: 20\n");
  const StudyOptions o = ParseArgs({"--set", "plant.mass=1", "--config", file.string(),
                                    "--set", "plant.mass=2", "--config", second.string()});
  EXPECT_DOUBLE_EQ(o.config().GetDouble("plant.mass"), 2.0);
  EXPECT_EQ(o.config().GetInt("plant.plate_mm"), 20);
}

TEST(StudyOptionsTest, UsageErrorsNameTheOption) {
  EXPECT_EQ(UsageErrorOf({"--bogus"}), "unknown option '--bogus'");
  EXPECT_EQ(UsageErrorOf({"--sedd", "3"}), "unknown option '--sedd'; did you mean '--seed'?");
  EXPECT_EQ(UsageErrorOf({"-x"}), "unknown option '-x'");
  EXPECT_EQ(UsageErrorOf({"stray"}), "unexpected argument 'stray' (options start with --)");
  EXPECT_EQ(UsageErrorOf({"--out"}), "--out: missing argument DIR");
  EXPECT_EQ(UsageErrorOf({"--config", "--quiet"}), "--config: missing argument FILE.yaml");
  EXPECT_EQ(UsageErrorOf({"--set"}), "--set: missing argument key.path=value");
  EXPECT_EQ(UsageErrorOf({"--set", "plant.mass"}), "--set plant.mass: expected key.path=value");
  EXPECT_EQ(UsageErrorOf({"--set", "=3"}), "--set =3: expected key.path=value");
  EXPECT_EQ(UsageErrorOf({"--quiet=yes"}), "--quiet takes no value");
  EXPECT_EQ(UsageErrorOf({"--out="}), "--out: empty directory name");
  EXPECT_EQ(UsageErrorOf({"--seed", "1", "--seed", "2"}), "--seed given more than once");
  EXPECT_EQ(UsageErrorOf({"--out", "a", "--out", "b"}), "--out given more than once");
}

TEST(StudyOptionsTest, SeedParsing) {
  EXPECT_EQ(ParseArgs({"--seed", "0"}).seed(), 0u);
  EXPECT_EQ(ParseArgs({"--seed", "12345678901234"}).seed(), 12345678901234u);
  EXPECT_EQ(UsageErrorOf({"--seed", "-1"}), "--seed -1: expected a non-negative integer");
  EXPECT_EQ(UsageErrorOf({"--seed", "+1"}), "--seed +1: expected a non-negative integer");
  EXPECT_EQ(UsageErrorOf({"--seed", "12x"}), "--seed 12x: expected a non-negative integer");
  EXPECT_EQ(UsageErrorOf({"--seed", "1.5"}), "--seed 1.5: expected a non-negative integer");
  EXPECT_EQ(UsageErrorOf({"--seed="}), "--seed : expected a non-negative integer");
  EXPECT_EQ(UsageErrorOf({"--seed", "18446744073709551616"}),
            "--seed 18446744073709551616: out of range (the seed is an unsigned 64-bit integer)");
}

TEST(StudyOptionsTest, ConfigErrorsPropagateAsConfigError) {
  try {
    ParseArgs({"--set", "plant.masss=3"});
    FAIL() << "no throw";
  } catch (const ConfigError& e) {
    EXPECT_STREQ(e.what(),
                 "--set plant.masss=3: unknown config key 'plant.masss'; did you mean "
                 "'plant.mass'?");
  }
}

TEST(StudyOptionsTest, HelpWinsOverEverything) {
  const StudyOptions o = ParseArgs({"--bogus", "--set", "nope=1", "-h"});
  EXPECT_TRUE(o.help_requested());
  EXPECT_TRUE(ParseArgs({"--help"}).help_requested());
  const std::string usage = StudyOptions::Usage(Spec());
  EXPECT_EQ(usage.rfind("usage: spinner-hover [--config FILE.yaml]", 0), 0u) << usage;
  EXPECT_NE(usage.find("Hovers and reports the yaw rate."), std::string::npos);
  EXPECT_NE(usage.find("default out/hover"), std::string::npos);
  EXPECT_NE(usage.find("  plant:\n    mass: 1.15  # kg\n"), std::string::npos) << usage;
}

TEST(StudyOptionsTest, EnsureOutDirCreatesOrExplains) {
  const TempDir dir;
  const StudyOptions o = ParseArgs({"--out", (dir.path() / "a" / "b").string()});
  EXPECT_EQ(o.EnsureOutDir(), dir.path() / "a" / "b");
  EXPECT_TRUE(std::filesystem::is_directory(dir.path() / "a" / "b"));
  dir.Write("file", "x");
  const StudyOptions bad = ParseArgs({"--out", (dir.path() / "file").string()});
  EXPECT_THROW(bad.EnsureOutDir(), UsageError);
}

// RunStudy: exit status, one-line messages on stderr, effective_config.yaml.
struct RunOutcome {
  int status = -1;
  std::string out;
  std::string err;
  bool body_ran = false;
};

RunOutcome RunWith(std::vector<std::string> args,
                   const std::function<int(const StudyOptions&)>& body) {
  args.insert(args.begin(), "spinner-hover");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  RunOutcome run;
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  run.status = RunStudy(static_cast<int>(argv.size()), argv.data(), Spec(),
                        [&](const StudyOptions& o) {
                          run.body_ran = true;
                          return body(o);
                        });
  run.err = ::testing::internal::GetCapturedStderr();
  run.out = ::testing::internal::GetCapturedStdout();
  return run;
}

TEST(RunStudyTest, SuccessWritesEffectiveConfigFirst) {
  const TempDir dir;
  const auto out = dir.path() / "out";
  const RunOutcome run = RunWith({"--out", out.string(), "--seed", "7", "--set", "plant.mass=2"},
                          [&](const StudyOptions& o) {
                            EXPECT_TRUE(std::filesystem::exists(o.out_dir() /
                                                                "effective_config.yaml"));
                            return 0;
                          });
  EXPECT_EQ(run.status, 0);
  EXPECT_TRUE(run.body_ran);
  EXPECT_EQ(run.err, "");
  const std::string text = ReadFile(out / "effective_config.yaml");
  EXPECT_NE(text.find("# seed: 7\n"), std::string::npos) << text;
  EXPECT_NE(text.find("# command: spinner-hover --out "), std::string::npos) << text;
  EXPECT_NE(text.find("plant:\n  mass: 2.0\n  plate_mm: 30\nduration: 10.0\nlabel: run\n"),
            std::string::npos)
      << text;
  // The file feeds back as --config and reproduces the configuration.
  const StudyOptions again = ParseArgs({"--config", (out / "effective_config.yaml").string()});
  EXPECT_DOUBLE_EQ(again.config().GetDouble("plant.mass"), 2.0);
  EXPECT_EQ(RunWith({"--out", out.string()}, [](const StudyOptions&) { return 3; }).status, 3);
}

TEST(RunStudyTest, BadOptionOrKeyIsOneLineAndStatus2) {
  const RunOutcome bad_option = RunWith({"--bogus"}, [](const StudyOptions&) { return 0; });
  EXPECT_EQ(bad_option.status, 2);
  EXPECT_FALSE(bad_option.body_ran);
  EXPECT_EQ(bad_option.err, "spinner-hover: error: unknown option '--bogus' (see --help)\n");

  const TempDir dir;
  const auto file = dir.Write("c.yaml", "plant:\n  masss: 2\n");
  const RunOutcome bad_key =
      RunWith({"--config", file.string()}, [](const StudyOptions&) { return 0; });
  EXPECT_EQ(bad_key.status, 2);
  EXPECT_EQ(bad_key.err, "spinner-hover: error: " + file.string() +
                             ":2: unknown config key 'plant.masss'; did you mean 'plant.mass'?\n");

  // A study's own validation through Config::ThrowInvalid is a user error too.
  const RunOutcome invalid =
      RunWith({"--out", (dir.path() / "o").string(), "--set", "plant.mass=-1"},
              [](const StudyOptions& o) -> int {
                o.config().ThrowInvalid("plant.mass", "must be positive");
              });
  EXPECT_EQ(invalid.status, 2);
  EXPECT_EQ(invalid.err,
            "spinner-hover: error: --set plant.mass=-1: invalid value for config key "
            "'plant.mass': must be positive\n");
}

TEST(RunStudyTest, BodyFailureIsStatus1) {
  const TempDir dir;
  const RunOutcome run = RunWith({"--out", dir.path().string()}, [](const StudyOptions&) -> int {
    throw std::runtime_error("integrator diverged\nat t = 3");
  });
  EXPECT_EQ(run.status, 1);
  EXPECT_EQ(run.err, "spinner-hover: failed: integrator diverged at t = 3\n");
}

TEST(RunStudyTest, HelpPrintsUsageAndStatus0) {
  const RunOutcome run = RunWith({"--help"}, [](const StudyOptions&) { return 1; });
  EXPECT_EQ(run.status, 0);
  EXPECT_FALSE(run.body_ran);
  EXPECT_EQ(run.out, StudyOptions::Usage(Spec()));
  EXPECT_EQ(run.err, "");
}

TEST(RunStudyTest, AnOutputDirectoryThatCannotBeWrittenIsStatus2BeforeTheRun) {
  const RunOutcome proc = RunWith({"--out", "/proc/self"}, [](const StudyOptions&) { return 0; });
  EXPECT_EQ(proc.status, 2);
  EXPECT_FALSE(proc.body_ran);
  EXPECT_EQ(proc.err, "spinner-hover: error: --out /proc/self: cannot write into the output "
                      "directory (see --help)\n");
}

TEST(RunStudyTest, AFailedRunLeavesNoResultsJsonOfAnEarlierRun) {
  const TempDir dir;
  const auto out = dir.path() / "out";
  std::filesystem::create_directories(out);
  std::ofstream(out / "results.json") << "{\"study\": \"hover\", \"old\": true}\n";
  const RunOutcome run = RunWith({"--out", out.string()}, [](const StudyOptions&) -> int {
    throw std::runtime_error("diverged");
  });
  EXPECT_EQ(run.status, 1);
  EXPECT_FALSE(std::filesystem::exists(out / "results.json"));
  EXPECT_TRUE(std::filesystem::exists(out / "effective_config.yaml"));
}

TEST(StudyOptionsTest, HelpExamplesNameRealKeys) {
  const std::string usage = StudyOptions::Usage(Spec());
  EXPECT_NE(usage.find("e.g. --set plant.mass=1.15"), std::string::npos) << usage;
  EXPECT_EQ(usage.find("plant.mass=1.2"), std::string::npos) << usage;
  StudySpec spec = Spec();
  spec.defaults_yaml += "start_m: [0.0, 1.0]\n";
  EXPECT_NE(StudyOptions::Usage(spec).find("or --set start_m=[0.0,1.0]"), std::string::npos)
      << StudyOptions::Usage(spec);
}

// A study with a config struct: every key checked before the output directory is touched,
// results.json only from a body that returned, the ranges in --help.
struct HoverConfig {
  double mass = 0, duration = 0;
  int plate_mm = 0;
  std::string label;
  void Serialize(Archive* a) {
    a->Visit("plant.mass", &mass, Positive(10.0));
    a->Visit("plant.plate_mm", &plate_mm, Between(10, 50));
    a->Visit("duration", &duration, Positive(100.0));
    a->Visit("label", &label, OneOf({"run", "test"}));
  }
};

double g_mass = 0;
void HoverBody(const StudyOptions&, const HoverConfig& c, Results* results) {
  g_mass = c.mass;
  results->Set("mass", c.mass);
}
void ThrowingBody(const StudyOptions&, const HoverConfig&, Results* results) {
  results->Set("mass", 1.0);
  throw std::runtime_error("diverged");
}

int RunSchema(std::vector<std::string> args,
              void (*body)(const StudyOptions&, const HoverConfig&, Results*),
              std::string* err = nullptr, std::string* out = nullptr) {
  args.insert(args.begin(), "spinner-hover");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int status = RunStudy(static_cast<int>(argv.size()), argv.data(), Spec(), body);
  const std::string e = ::testing::internal::GetCapturedStderr();
  const std::string o = ::testing::internal::GetCapturedStdout();
  if (err != nullptr) *err = e;
  if (out != nullptr) *out = o;
  return status;
}

TEST(RunStudyTest, WithAConfigStructEveryKeyIsCheckedAndResultsAreWrittenAtTheEnd) {
  const TempDir dir;
  const auto out = dir.path() / "out";
  g_mass = 0;
  ASSERT_EQ(RunSchema({"--out", out.string(), "--set", "plant.mass=2"}, HoverBody), 0);
  EXPECT_EQ(g_mass, 2.0);
  EXPECT_NE(ReadFile(out / "results.json").find("\"mass\": 2.0"), std::string::npos);

  std::string err;
  const auto bad = dir.path() / "bad";
  EXPECT_EQ(RunSchema({"--out", bad.string(), "--set", "plant.plate_mm=60"}, HoverBody, &err), 2);
  EXPECT_EQ(err, "spinner-hover: error: --set plant.plate_mm=60: invalid value for config key "
                 "'plant.plate_mm': must be in [10, 50], got 60\n");
  EXPECT_FALSE(std::filesystem::exists(bad)) << "nothing is written for a bad configuration";
  // ... and an earlier run's results.json does not stay to claim success.
  ASSERT_TRUE(std::filesystem::exists(out / "results.json"));
  EXPECT_EQ(RunSchema({"--out", out.string(), "--set", "plant.plate_mm=60"}, HoverBody, &err), 2);
  EXPECT_FALSE(std::filesystem::exists(out / "results.json"));
  EXPECT_TRUE(std::filesystem::exists(out / "effective_config.yaml"));

  EXPECT_EQ(RunSchema({"--out", out.string()}, ThrowingBody, &err), 1);
  EXPECT_FALSE(std::filesystem::exists(out / "results.json"));

  std::string help;
  EXPECT_EQ(RunSchema({"--help"}, HoverBody, nullptr, &help), 0);
  EXPECT_NE(help.find("checks (every key is checked, whether the chosen options use it or not):\n"
                      "  plant.mass: a number in (0, 10]\n"
                      "  plant.plate_mm: an integer in [10, 50]\n"),
            std::string::npos)
      << help;
}

}  // namespace
}  // namespace spinner::examples
