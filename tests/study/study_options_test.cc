#include "spinner/study/study_options.h"

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace spinner::examples
