#include "spinner/study/config.h"

#include <gtest/gtest.h>

#include <string>

#include "tests/test_utilities/temp_dir.h"

namespace spinner::study {
namespace {

using testing::TempDir;

constexpr const char* kDefaults = R"(# a study's defaults
plant:
  mass: 1.15          # kg
  inertia: [5.59e-3, 5.77e-3, 6.05e-3]
  motor:
    tau: 0.03
    count: 3
scenario: garage
trials: 3
verbose: false
dt: 0.005
)";

Config Defaults() { return Config::FromDefaults(kDefaults); }

// The message of the ConfigError that `f` throws, or "" if it throws nothing.
template <typename F>
std::string ConfigErrorOf(F f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "";
}

template <typename F>
std::string LogicErrorOf(F f) {
  try {
    f();
  } catch (const std::logic_error& e) {
    return e.what();
  }
  return "";
}

TEST(ConfigTest, DefaultsFixTypesAndValues) {
  const Config c = Defaults();
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.mass"), 1.15);
  EXPECT_EQ(c.GetDoubles("plant.inertia"), (std::vector<double>{5.59e-3, 5.77e-3, 6.05e-3}));
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.motor.tau"), 0.03);
  EXPECT_EQ(c.GetInt("plant.motor.count"), 3);
  EXPECT_EQ(c.GetString("scenario"), "garage");
  EXPECT_EQ(c.GetInt("trials"), 3);
  EXPECT_DOUBLE_EQ(c.GetDouble("trials"), 3.0);  // an integer reads as a double too
  EXPECT_FALSE(c.GetBool("verbose"));
  EXPECT_EQ(c.Keys(), (std::vector<std::string>{"plant", "scenario", "trials", "verbose", "dt"}));
  EXPECT_TRUE(c.Has("plant.motor.tau"));
  EXPECT_TRUE(c.Has("plant"));
  EXPECT_FALSE(c.Has("plant.motor.tau.x"));
  EXPECT_FALSE(c.Has("plant.masss"));
  EXPECT_FALSE(c.Has(""));
  EXPECT_EQ(c.Where("plant.mass"), "defaults");
}

TEST(ConfigTest, MergeFileOverridesAndRecordsWhere) {
  const TempDir dir;
  const auto file = dir.Write("user.yaml", "plant:\n  mass: 2\n  motor:\n    tau: 0.05\n"
                                           "scenario: forest\nverbose: true\n");
  Config c = Defaults();
  c.MergeFile(file);
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.mass"), 2.0);  // integer accepted for a number
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.motor.tau"), 0.05);
  EXPECT_EQ(c.GetInt("plant.motor.count"), 3);  // untouched
  EXPECT_EQ(c.GetString("scenario"), "forest");
  EXPECT_TRUE(c.GetBool("verbose"));
  EXPECT_EQ(c.Where("plant.mass"), file.string() + ":2");
  EXPECT_EQ(c.Where("plant.motor.tau"), file.string() + ":4");
  EXPECT_EQ(c.Where("dt"), "defaults");
}

TEST(ConfigTest, UnknownKeyInFileNamesFileLineAndSuggestion) {
  const TempDir dir;
  const auto file = dir.Write("typo.yaml", "# comment\nplant:\n  masss: 3\n");
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeFile(file); }),
            file.string() + ":3: unknown config key 'plant.masss'; did you mean 'plant.mass'?");
}

TEST(ConfigTest, UnknownKeyWithoutCloseMatchHasNoSuggestion) {
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("trials: 2\nbogus_key: 1\n", "f.yaml"); }),
            "f.yaml:2: unknown config key 'bogus_key'");
}

TEST(ConfigTest, KeyAtWrongDepthSuggestsFullPath) {
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("tau: 0.1\n", "f.yaml"); }),
            "f.yaml:1: unknown config key 'tau'; did you mean 'plant.motor.tau'?");
}

TEST(ConfigTest, DottedKeysInFilesArePaths) {
  Config c = Defaults();
  c.MergeYaml("plant.motor.tau: 0.07\nplant:\n  motor.count: 4\n", "f.yaml");
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.motor.tau"), 0.07);
  EXPECT_EQ(c.GetInt("plant.motor.count"), 4);
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant.mas: 1\n", "f.yaml"); }),
            "f.yaml:1: unknown config key 'plant.mas'; did you mean 'plant.mass'?");
}

TEST(ConfigTest, WrongTypeNamesKeyExpectedAndGiven) {
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant:\n  mass: heavy\n", "f.yaml"); }),
            "f.yaml:2: config key 'plant.mass' expects a number, got string 'heavy'");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("trials: 3.5\n", "f.yaml"); }),
            "f.yaml:1: config key 'trials' expects an integer, got number 3.5");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("verbose: 1\n", "f.yaml"); }),
            "f.yaml:1: config key 'verbose' expects a bool, got integer 1");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("\nplant: 3\n", "f.yaml"); }),
            "f.yaml:2: config key 'plant' expects a map, got integer 3");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant:\n  inertia: 1.0\n", "f.yaml"); }),
            "f.yaml:2: config key 'plant.inertia' expects a sequence of numbers, got number 1.0");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant:\n  inertia: [1, x, 3]\n", "f.yaml"); }),
            "f.yaml:2: config key 'plant.inertia' expects a sequence of numbers, element 1 is "
            "string 'x'");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant:\n  mass: [1]\n", "f.yaml"); }),
            "f.yaml:2: config key 'plant.mass' expects a number, got a sequence");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("scenario:\n", "f.yaml"); }),
            "f.yaml:1: config key 'scenario' expects a string, got no value");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("trials: 99999999999\n", "f.yaml"); }),
            "f.yaml:1: config key 'trials' expects an integer, got 99999999999 (out of range)");
}

TEST(ConfigTest, StringKeysTakeAnyScalarAndQuotedNumbersAreStrings) {
  Config c = Defaults();
  c.MergeYaml("scenario: 3\n", "f.yaml");
  EXPECT_EQ(c.GetString("scenario"), "3");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant:\n  mass: '3'\n", "f.yaml"); }),
            "f.yaml:2: config key 'plant.mass' expects a number, got string '3'");
}

TEST(ConfigTest, NonFiniteNumbersAreRejectedWhereTheyEnter) {
  for (const char* text : {".nan", "nan", "NaN", ".inf", "-.inf", "+.Inf", "inf", "-infinity",
                           "1e999"}) {
    Config c = Defaults();
    const std::string file_error = ConfigErrorOf([&] {
      c.MergeYaml("plant:\n  mass: " + std::string(text) + "\n", "f.yaml");
    });
    EXPECT_EQ(file_error, "f.yaml:2: config key 'plant.mass' expects a finite number, got '" +
                              std::string(text) +
                              "' (NaN, infinity and out-of-range numbers are not allowed)");
    const std::string set_error = ConfigErrorOf([&] { c.Set("dt", text); });
    EXPECT_EQ(set_error.rfind("--set dt=" + std::string(text) +
                                  ": config key 'dt' expects a finite number",
                              0),
              0u)
        << set_error;
    EXPECT_DOUBLE_EQ(c.GetDouble("plant.mass"), 1.15);
  }
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.Set("plant.inertia", "[1, .nan, 3]"); }),
            "--set plant.inertia=[1, .nan, 3]: config key 'plant.inertia[1]' expects a finite "
            "number, got '.nan' (NaN, infinity and out-of-range numbers are not allowed)");
}

TEST(ConfigTest, SetParsesScalarsAndFlowSequences) {
  Config c = Defaults();
  c.Set("plant.mass", "2");
  c.Set("plant.inertia", "[1, 2.5, 3e-3]");
  c.Set("verbose", "true");
  c.Set("scenario", "forest");
  c.Set("plant.motor", "{tau: 0.04}");
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.mass"), 2.0);
  EXPECT_EQ(c.GetDoubles("plant.inertia"), (std::vector<double>{1.0, 2.5, 3e-3}));
  EXPECT_TRUE(c.GetBool("verbose"));
  EXPECT_EQ(c.GetString("scenario"), "forest");
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.motor.tau"), 0.04);
  EXPECT_EQ(c.Where("plant.mass"), "--set plant.mass=2");
  c.Set("plant.inertia", "[]");
  EXPECT_TRUE(c.GetDoubles("plant.inertia").empty());
}

TEST(ConfigTest, SetErrorsStartWithTheSetOption) {
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.Set("plant.masss", "3"); }),
            "--set plant.masss=3: unknown config key 'plant.masss'; did you mean 'plant.mass'?");
  EXPECT_EQ(ConfigErrorOf([&] { c.Set("trials", "2.5"); }),
            "--set trials=2.5: config key 'trials' expects an integer, got number 2.5");
  EXPECT_EQ(ConfigErrorOf([&] { c.Set("plant.mass.x", "1"); }),
            "--set plant.mass.x=1: unknown config key 'plant.mass.x'; did you mean 'plant.mass'?");
  EXPECT_EQ(ConfigErrorOf([&] { c.Set("plant..mass", "1"); }),
            "--set plant..mass=1: malformed config key 'plant..mass'");
  EXPECT_EQ(ConfigErrorOf([&] { c.Set("plant.mass", "1", "my origin"); }), "");
  EXPECT_EQ(ConfigErrorOf([&] { c.Set("plant.mass", "x", "my origin"); }),
            "my origin: config key 'plant.mass' expects a number, got string 'x'");
  const std::string syntax = ConfigErrorOf([&] { c.Set("plant.inertia", "[1, 2"); });
  EXPECT_EQ(syntax.rfind("--set plant.inertia=[1, 2: cannot parse the value: ", 0), 0u) << syntax;
}

TEST(ConfigTest, FailedOverlaysLeaveTheConfigUnchanged) {
  Config c = Defaults();
  EXPECT_NE(ConfigErrorOf([&] { c.MergeYaml("trials: 5\nplant:\n  mass: x\n", "f.yaml"); }), "");
  EXPECT_EQ(c.GetInt("trials"), 3);
  EXPECT_NE(ConfigErrorOf([&] { c.Set("plant.motor", "{tau: 0.2, count: x}"); }), "");
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.motor.tau"), 0.03);
}

TEST(ConfigTest, FileProblems) {
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeFile("/nonexistent/x.yaml"); }),
            "cannot read config file '/nonexistent/x.yaml'");
  const std::string syntax = ConfigErrorOf([&] { c.MergeYaml("plant: [1, 2\n", "f.yaml"); });
  EXPECT_EQ(syntax.rfind("f.yaml:", 0), 0u) << syntax;
  EXPECT_NE(syntax.find("YAML syntax error"), std::string::npos) << syntax;
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("- 1\n- 2\n", "f.yaml"); }),
            "f.yaml:1: expected a map of config keys, got a sequence");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("# only a comment\n", "f.yaml"); }), "");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant:\n", "f.yaml"); }), "");  // empty map entry
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.mass"), 1.15);
}

TEST(ConfigTest, ADirectoryOrAnEmptyFileIsNotAConfigFile) {
  const TempDir dir;
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeFile(dir.path()); }),
            "cannot read config file '" + dir.path().string() + "': it is a directory");
  const auto empty = dir.Write("empty.yaml", "");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeFile(empty); }),
            empty.string() + ": the config file holds no keys (it is empty or only comments)");
  const auto comments = dir.Write("comments.yaml", "# nothing here\n\n");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeFile(comments); }),
            comments.string() + ": the config file holds no keys (it is empty or only comments)");
}

TEST(ConfigTest, AKeyGivenTwiceInOneFileNamesBothPlaces) {
  Config c = Defaults();
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("trials: 4\ntrials: 5\n", "f.yaml"); }),
            "f.yaml:2: config key 'trials' is given twice (also at f.yaml:1)");
  EXPECT_EQ(ConfigErrorOf([&] { c.MergeYaml("plant:\n  mass: 1\nplant.mass: 2\n", "f.yaml"); }),
            "f.yaml:3: config key 'plant.mass' is given twice (also at f.yaml:2)");
  EXPECT_EQ(ConfigErrorOf([&] {
              c.MergeYaml("plant:\n  mass: 1\nverbose: true\nplant:\n  mass: 2\n", "f.yaml");
            }),
            "f.yaml:5: config key 'plant.mass' is given twice (also at f.yaml:2)");
  EXPECT_EQ(c.GetInt("trials"), 3);  // all-or-nothing
  // Across sources the later one wins, as documented.
  c.MergeYaml("trials: 4\n", "a.yaml");
  c.MergeYaml("trials: 5\n", "b.yaml");
  EXPECT_EQ(c.GetInt("trials"), 5);
}

TEST(ConfigTest, LeafPathsTypesAndValueTexts) {
  const Config c = Defaults();
  const std::vector<std::string> leaves = c.LeafPaths();
  EXPECT_EQ(leaves, (std::vector<std::string>{"plant.mass", "plant.inertia", "plant.motor.tau",
                                              "plant.motor.count", "scenario", "trials", "verbose",
                                              "dt"}));
  EXPECT_EQ(c.Sub("plant.motor").LeafPaths(), (std::vector<std::string>{"tau", "count"}));
  EXPECT_EQ(c.TypeOf("plant.mass"), "a number");
  EXPECT_EQ(c.TypeOf("plant.inertia"), "a sequence of numbers");
  EXPECT_EQ(c.TypeOf("plant"), "a map");
  EXPECT_EQ(c.ValueText("plant.mass"), "1.15");
  EXPECT_EQ(c.ValueText("plant.inertia"), "[0.00559, 0.00577, 0.00605]");
  EXPECT_EQ(c.ValueText("scenario"), "garage");
  EXPECT_EQ(c.ValueText("trials"), "3");
}

TEST(ConfigTest, SubIsAViewWithFullPaths) {
  Config c = Defaults();
  const Config plant = c.Sub("plant");
  EXPECT_EQ(plant.prefix(), "plant");
  EXPECT_DOUBLE_EQ(plant.GetDouble("mass"), 1.15);
  const Config motor = plant.Sub("motor");
  EXPECT_EQ(motor.prefix(), "plant.motor");
  EXPECT_EQ(motor.GetInt("count"), 3);
  EXPECT_EQ(motor.Keys(), (std::vector<std::string>{"tau", "count"}));
  EXPECT_EQ(c.Sub("plant.motor").GetInt("count"), 3);
  EXPECT_EQ(LogicErrorOf([&] { motor.GetDouble("tauu"); }),
            "Config::GetDouble('plant.motor.tauu'): no such key in the defaults");
  EXPECT_EQ(ConfigErrorOf([&] { Config m = motor; m.Set("taux", "1"); }),
            "--set taux=1: unknown config key 'plant.motor.taux'; did you mean "
            "'plant.motor.tau'?");

  // Value semantics: the view keeps what it saw; a new view sees the change.
  c.Set("plant.mass", "2.5");
  EXPECT_DOUBLE_EQ(plant.GetDouble("mass"), 1.15);
  EXPECT_DOUBLE_EQ(c.Sub("plant").GetDouble("mass"), 2.5);
  Config copy = c;
  copy.Set("plant.mass", "3");
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.mass"), 2.5);

  Config sub = c.Sub("plant");
  sub.Set("motor.tau", "0.5");
  EXPECT_DOUBLE_EQ(sub.GetDouble("motor.tau"), 0.5);
  EXPECT_DOUBLE_EQ(c.GetDouble("plant.motor.tau"), 0.03);
}

TEST(ConfigTest, GetterMisuseIsALogicErrorNamingThePath) {
  const Config c = Defaults();
  EXPECT_EQ(LogicErrorOf([&] { c.GetDouble("plant.masss"); }),
            "Config::GetDouble('plant.masss'): no such key in the defaults");
  EXPECT_EQ(LogicErrorOf([&] { c.GetInt("plant.mass"); }),
            "Config::GetInt('plant.mass'): the key holds a number");
  EXPECT_EQ(LogicErrorOf([&] { c.GetBool("scenario"); }),
            "Config::GetBool('scenario'): the key holds a string");
  EXPECT_EQ(LogicErrorOf([&] { c.GetString("plant"); }),
            "Config::GetString('plant'): the key holds a map");
  EXPECT_EQ(LogicErrorOf([&] { c.GetDoubles("dt"); }),
            "Config::GetDoubles('dt'): the key holds a number");
  EXPECT_EQ(LogicErrorOf([&] { c.Sub("trials"); }),
            "Config::Sub('trials'): the key holds an integer");
  EXPECT_EQ(LogicErrorOf([&] { c.GetDouble("dt.x"); }),
            "Config::GetDouble('dt.x'): no such key in the defaults");
}

TEST(ConfigTest, ThrowInvalidNamesWhereTheValueCameFrom) {
  Config c = Defaults();
  c.MergeYaml("plant:\n  mass: -1\n", "user.yaml");
  EXPECT_EQ(ConfigErrorOf([&] { c.ThrowInvalid("plant.mass", "must be positive"); }),
            "user.yaml:2: invalid value for config key 'plant.mass': must be positive");
  EXPECT_EQ(ConfigErrorOf([&] { c.Sub("plant").ThrowInvalid("mass", "must be positive"); }),
            "user.yaml:2: invalid value for config key 'plant.mass': must be positive");
}

TEST(ConfigTest, ToYamlRoundTrips) {
  Config c = Config::FromDefaults(R"(
a:
  x: 1.0
  big: 1e+20
  n: -7
  list: [0.1, 2, -3.5e-9]
  empty: []
  nothing: {}
s_plain: hello/world.txt
s_true: "true"
s_num: "12"
s_odd: "a: b # c\t\"q\" \\ end"
flag: true
)");
  c.Set("a.x", "0.30000000000000004");
  c.Set("a.list", "[1e-300, 123456789.125]");
  c.Set("s_plain", "'it''s'");
  const std::string yaml = c.ToYaml();
  Config back = Config::FromDefaults(yaml);  // reads as defaults: the types survive
  EXPECT_EQ(back.ToYaml(), yaml);
  EXPECT_EQ(back.GetDouble("a.x"), 0.30000000000000004);
  EXPECT_EQ(back.GetDouble("a.big"), 1e20);
  EXPECT_EQ(back.GetInt("a.n"), -7);
  EXPECT_EQ(back.GetDoubles("a.list"), (std::vector<double>{1e-300, 123456789.125}));
  EXPECT_TRUE(back.GetDoubles("a.empty").empty());
  EXPECT_TRUE(back.Sub("a.nothing").Keys().empty());
  EXPECT_EQ(back.GetString("s_plain"), "it's");
  EXPECT_EQ(back.GetString("s_true"), "true");
  EXPECT_EQ(back.GetString("s_num"), "12");
  EXPECT_EQ(back.GetString("s_odd"), "a: b # c\t\"q\" \\ end");
  EXPECT_TRUE(back.GetBool("flag"));
  // And it merges back onto the original defaults.
  Config fresh = Config::FromDefaults(yaml);
  fresh.MergeYaml(yaml, "effective.yaml");
  EXPECT_EQ(fresh.ToYaml(), yaml);
  EXPECT_EQ(Config().ToYaml(), "{}\n");
  EXPECT_NE(yaml.find("  x: 0.30000000000000004\n"), std::string::npos) << yaml;
}

TEST(ConfigTest, BadDefaultsAreLogicErrors) {
  EXPECT_NE(LogicErrorOf([] { Config::FromDefaults("a: [1, 2"); }).find("YAML syntax error"),
            std::string::npos);
  EXPECT_EQ(LogicErrorOf([] { Config::FromDefaults("a:\n  b:\n"); }),
            "Config defaults:2: 'a.b' has no value; every key needs a typed default");
  EXPECT_EQ(LogicErrorOf([] { Config::FromDefaults("x: .nan\n"); }),
            "Config defaults:1: 'x' is not a finite number");
  EXPECT_EQ(LogicErrorOf([] { Config::FromDefaults("names: [a, b]\n"); }),
            "Config defaults:1: 'names': only sequences of finite numbers are supported, got "
            "string 'a'");
  EXPECT_EQ(LogicErrorOf([] { Config::FromDefaults("a.b: 1\n"); }),
            "Config defaults:1: keys must be non-empty strings without '.' (under '')");
  EXPECT_EQ(LogicErrorOf([] { Config::FromDefaults("- 1\n"); }),
            "Config defaults:1: the defaults must be a map of keys");
  EXPECT_TRUE(Config::FromDefaults("").Keys().empty());
}

}  // namespace
}  // namespace spinner::examples
