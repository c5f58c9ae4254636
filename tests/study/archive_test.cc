#include "spinner/study/archive.h"

#include <gtest/gtest.h>

#include <string>
#include <vector>

#include "tests/test_utilities/expect_message.h"

namespace spinner::study {
namespace {

using ::spinner::testing::MessageOf;

constexpr const char* kDefaults = R"(plant:
  mass_kg: 1.15
  start_m: [0.0, 0.0, 1.0]
open_loop:
  t_end_s: 10.0
  step_s: 0.001
study:
  trials: 3
  integrator: rk4
  waypoints_m: [0.0, 0.0, 1.0, 5.0, 0.0, 1.0]
  verbose: false
  address: 127.0.0.1
  key_hex: ""
)";

// A study's configuration, declared once.
struct Example {
  double mass_kg = 0;
  Eigen::Vector3d start_m = Eigen::Vector3d::Zero();
  double t_end_s = 0, step_s = 0;
  int trials = 0;
  std::string integrator, address, key;
  std::vector<double> waypoints;
  bool verbose = true;

  void Serialize(Archive* a) {
    a->Visit("plant.mass_kg", &mass_kg, Positive(100.0));
    a->Visit("plant.start_m", &start_m, Between(-1e3, 1e3));
    a->Visit("open_loop.t_end_s", &t_end_s, Positive(1000.0));
    a->Visit("open_loop.step_s", &step_s, Positive(0.1));
    a->Require("open_loop.step_s", step_s <= t_end_s / 10, "must be at most a tenth of open_loop.t_end_s");
    a->Visit("study.trials", &trials, Between(1, 100));
    a->Visit("study.integrator", &integrator, OneOf({"rk4", "euler"}));
    a->Visit("study.waypoints_m", &waypoints, Between(-1e3, 1e3), Groups(3, 2, 100));
    a->Visit("study.verbose", &verbose);
    a->Visit("study.address", &address, IpAddress());
    a->Visit("study.key_hex", &key, HexBytes(4, true));
  }
};

Config With(const std::string& key, const std::string& value) {
  Config c = Config::FromDefaults(kDefaults);
  c.Set(key, value);
  return c;
}

std::string ErrorOf(const Config& c) {
  return MessageOf([&] { Read<Example>(c); });
}

TEST(ArchiveTest, ReadsEveryFieldFromItsKey) {
  Config c = Config::FromDefaults(kDefaults);
  c.MergeYaml("plant:\n  mass_kg: 2\nstudy:\n  integrator: euler\n  key_hex: 0a0B0c0D\n", "my.yaml");
  const Example e = Read<Example>(c);
  EXPECT_EQ(e.mass_kg, 2.0);  // an integer literal on a number key
  EXPECT_EQ(e.start_m, Eigen::Vector3d(0, 0, 1));
  EXPECT_EQ(e.t_end_s, 10.0);
  EXPECT_EQ(e.step_s, 0.001);
  EXPECT_EQ(e.trials, 3);
  EXPECT_EQ(e.integrator, "euler");
  EXPECT_EQ(e.waypoints.size(), 6u);
  EXPECT_FALSE(e.verbose);
  EXPECT_EQ(e.address, "127.0.0.1");
  EXPECT_EQ(e.key, "0a0B0c0D");
}

TEST(ArchiveTest, OutOfRangeValuesNameTheKeyWhereItCameFromAndTheRange) {
  EXPECT_EQ(ErrorOf(With("plant.mass_kg", "-1")),
            "--set plant.mass_kg=-1: invalid value for config key 'plant.mass_kg': must be in "
            "(0, 100], got -1");
  EXPECT_EQ(ErrorOf(With("plant.mass_kg", "1e308")),
            "--set plant.mass_kg=1e308: invalid value for config key 'plant.mass_kg': must be in "
            "(0, 100], got 1e+308");
  EXPECT_EQ(ErrorOf(With("open_loop.t_end_s", "1e9")),
            "--set open_loop.t_end_s=1e9: invalid value for config key 'open_loop.t_end_s': must "
            "be in (0, 1000], got 1e+09");
  EXPECT_EQ(ErrorOf(With("study.trials", "0")),
            "--set study.trials=0: invalid value for config key 'study.trials': must be in "
            "[1, 100], got 0");
  EXPECT_EQ(ErrorOf(With("study.integrator", "rk5")),
            "--set study.integrator=rk5: invalid value for config key 'study.integrator': must be "
            "one of rk4, euler, got 'rk5'");
  EXPECT_EQ(ErrorOf(With("plant.start_m", "[1, 2]")),
            "--set plant.start_m=[1, 2]: invalid value for config key 'plant.start_m': needs 3 "
            "numbers, got 2");
  EXPECT_EQ(ErrorOf(With("plant.start_m", "[1, 2, 1e6]")),
            "--set plant.start_m=[1, 2, 1e6]: invalid value for config key 'plant.start_m': "
            "element 2 must be in [-1000, 1000], got 1e+06");
  EXPECT_EQ(ErrorOf(With("study.waypoints_m", "[1, 2, 3, 4]")),
            "--set study.waypoints_m=[1, 2, 3, 4]: invalid value for config key "
            "'study.waypoints_m': needs 2 to 100 triples of numbers, got 4");
  EXPECT_EQ(ErrorOf(With("study.address", "localhost")),
            "--set study.address=localhost: invalid value for config key 'study.address': must "
            "be a numeric IPv4 or IPv6 address, got 'localhost'");
  EXPECT_EQ(ErrorOf(With("study.key_hex", "xyz")),
            "--set study.key_hex=xyz: invalid value for config key 'study.key_hex': must be 8 "
            "hex digits (a 4-byte key) or empty, got 3 characters");
  // From a file: FILE:LINE.
  Config c = Config::FromDefaults(kDefaults);
  c.MergeYaml("plant:\n  mass_kg: 0\n", "my.yaml");
  EXPECT_EQ(ErrorOf(c), "my.yaml:2: invalid value for config key 'plant.mass_kg': must be in "
                        "(0, 100], got 0");
}

TEST(ArchiveTest, ARuleBlamesTheKeyTheUserWrote) {
  Config short_run = With("open_loop.t_end_s", "0.5");
  short_run.Set("open_loop.step_s", "0.09");
  EXPECT_EQ(ErrorOf(short_run),
            "--set open_loop.step_s=0.09: invalid value for config key 'open_loop.step_s': must be "
            "at most a tenth of open_loop.t_end_s");
  // A rule on one key names that key, wherever its value came from.
  EXPECT_EQ(ErrorOf(With("open_loop.t_end_s", "0.005")),
            "defaults: invalid value for config key 'open_loop.step_s': must be at most a tenth of "
            "open_loop.t_end_s");
  // A rule on several keys names the first one the user set.
  struct Pair {
    double a = 0, b = 0;
    void Serialize(Archive* ar) {
      ar->Visit("open_loop.t_end_s", &a, Positive(1000.0));
      ar->Visit("open_loop.step_s", &b, Positive(0.1));
      ar->Require({"open_loop.step_s", "open_loop.t_end_s"}, b <= a / 10, "step_s above t_end_s / 10");
    }
  };
  Config c = Config::FromDefaults("open_loop:\n  t_end_s: 10.0\n  step_s: 0.001\n");
  c.Set("open_loop.t_end_s", "0.005");
  EXPECT_EQ(MessageOf([&] { Read<Pair>(c); }),
            "--set open_loop.t_end_s=0.005: invalid value for config key 'open_loop.t_end_s': "
            "step_s above t_end_s / 10");
}

TEST(ArchiveTest, ALoadersErrorOnADefaultNamesTheKeyTheUserWrote) {
  Config c = With("plant.mass_kg", "50");
  Archive a(c);
  const auto loader = [&] {  // a library's relation check, on the key it knows
    if (c.GetDouble("plant.mass_kg") > 10.0) c.ThrowInvalid("open_loop.step_s", "is too long for this mass");
  };
  EXPECT_EQ(MessageOf([&] { a.Load({"plant"}, loader); }),
            "--set plant.mass_kg=50: invalid value for config key 'plant.mass_kg': with it, config key "
            "'open_loop.step_s' (its default) is too long for this mass");
  // Nothing the user set in the subtrees: the loader's own message.
  EXPECT_EQ(MessageOf([&] { a.Load({"study"}, loader); }),
            "defaults: invalid value for config key 'open_loop.step_s': is too long for this mass");
}

TEST(ArchiveTest, EveryKeyIsChecked) {
  // A key the study does not use with these options is still range-checked: Read visits all.
  EXPECT_NE(ErrorOf(With("study.key_hex", "00")).find("study.key_hex"), std::string::npos);
}

TEST(ArchiveTest, SchemaMistakesAreLogicErrors) {
  struct Missing {
    double m = 0;
    void Serialize(Archive* a) { a->Visit("plant.mass_kg", &m, Positive(10.0)); }
  };
  EXPECT_THROW(Read<Missing>(Config::FromDefaults(kDefaults)), std::logic_error);
  EXPECT_EQ(MessageOf([] { Read<Missing>(Config::FromDefaults(kDefaults)); }),
            "study::Archive: config key 'plant.start_m' has no Visit or Check (every key needs its "
            "range)");
  struct Twice {
    double m = 0;
    void Serialize(Archive* a) {
      a->Check("plant.mass_kg", Positive(10.0));
      a->Visit("plant.mass_kg", &m, Positive(10.0));
    }
  };
  EXPECT_EQ(MessageOf([] { Read<Twice>(Config::FromDefaults(kDefaults)); }),
            "study::Archive: config key 'plant.mass_kg' is visited twice");
  struct Unknown {
    double m = 0;
    void Serialize(Archive* a) { a->Visit("plant.mass", &m, Positive(10.0)); }
  };
  EXPECT_EQ(MessageOf([] { Read<Unknown>(Config::FromDefaults(kDefaults)); }),
            "study::Archive: no config key 'plant.mass' in the defaults");
  struct WrongType {
    int trials = 0;
    void Serialize(Archive* a) { a->Visit("plant.mass_kg", &trials, Between(1, 3)); }
  };
  EXPECT_THROW(Read<WrongType>(Config::FromDefaults(kDefaults)), std::logic_error);
  EXPECT_THROW(Between(2, 1), std::logic_error);
}

TEST(ArchiveTest, EntriesDescribeEachKeyForHelp) {
  Example e;
  Archive a(Config::FromDefaults(kDefaults));
  e.Serialize(&a);
  a.Finish();
  std::vector<std::string> lines;
  for (const Archive::Entry& entry : a.entries()) lines.push_back(entry.key + ": " + entry.what);
  ASSERT_GE(lines.size(), 5u);
  EXPECT_EQ(lines[0], "plant.mass_kg: a number in (0, 100]");
  EXPECT_EQ(lines[1], "plant.start_m: 3 numbers, each in [-1000, 1000]");
  EXPECT_EQ(lines[4], "open_loop.step_s: rule: must be at most a tenth of open_loop.t_end_s");
  EXPECT_EQ(lines[5], "study.trials: an integer in [1, 100]");
}

TEST(ArchiveTest, ASubViewReportsFullKeys) {
  const Config c = With("plant.mass_kg", "500");
  struct Plant {
    double m = 0;
    Eigen::Vector3d s;
    void Serialize(Archive* a) {
      a->Visit("mass_kg", &m, Positive(100.0));
      a->Visit("start_m", &s, Between(-1, 1));
    }
  };
  EXPECT_EQ(MessageOf([&] { Read<Plant>(c.Sub("plant")); }),
            "--set plant.mass_kg=500: invalid value for config key 'plant.mass_kg': must be in "
            "(0, 100], got 500");
}

TEST(ArchiveTest, ASubArchiveVisitsKeysRelativeToItsPrefix) {
  struct Split {
    Example e;
    void Serialize(Archive* a) {
      Archive plant = a->Sub("plant");
      plant.Visit("mass_kg", &e.mass_kg, Positive(100.0));
      plant.Visit("start_m", &e.start_m, Between(-1e3, 1e3));
      Archive open_loop = a->Sub("open_loop");
      open_loop.Visit("t_end_s", &e.t_end_s, Positive(1000.0));
      open_loop.Visit("step_s", &e.step_s, Positive(0.1));
      open_loop.Require({"step_s", "t_end_s"}, e.step_s <= e.t_end_s / 10, "too long a step");
      Archive study = a->Sub("study");
      study.Visit("trials", &e.trials, Between(1, 100));
      study.Visit("integrator", &e.integrator, OneOf({"rk4", "euler"}));
      study.Visit("waypoints_m", &e.waypoints, Between(-1e3, 1e3), Groups(3, 2, 100));
      study.Visit("verbose", &e.verbose);
      study.Visit("address", &e.address, IpAddress());
    }
  };
  // study.key_hex is not visited: the root's Finish sees what the sub-archives visited, and that.
  EXPECT_EQ(MessageOf([] { Read<Split>(Config::FromDefaults(kDefaults)); }),
            "study::Archive: config key 'study.key_hex' has no Visit or Check (every key needs its range)");
  Config c = With("open_loop.t_end_s", "0.001");
  Archive a(c);
  Split split;
  EXPECT_EQ(MessageOf([&] { split.Serialize(&a); }),
            "--set open_loop.t_end_s=0.001: invalid value for config key 'open_loop.t_end_s': too long a step");
  Archive b(Config::FromDefaults(kDefaults));
  split.Serialize(&b);
  EXPECT_EQ(b.entries()[2].key, "open_loop.t_end_s");
}

TEST(ArchiveTest, RangesAndLengthsPrint) {
  EXPECT_EQ(Positive(2.5).ToString(), "(0, 2.5]");
  EXPECT_EQ(NonNegative(1).ToString(), "[0, 1]");
  EXPECT_EQ(Above(-1, 1).ToString(), "(-1, 1]");
  EXPECT_TRUE(Positive(1).Contains(1.0));
  EXPECT_FALSE(Positive(1).Contains(0.0));
  EXPECT_EQ(Exactly(1).ToString(), "1 number");
  EXPECT_EQ(Lengths(1, 8).ToString(), "1 to 8 numbers");
  EXPECT_EQ(Groups(2, 1, 1).ToString(), "1 pair of numbers");
  EXPECT_EQ(Groups(3, 2, 100).ToString(), "2 to 100 triples of numbers");
  EXPECT_TRUE(Groups(3, 2, 4).Contains(9));
  EXPECT_FALSE(Groups(3, 2, 4).Contains(8));
  EXPECT_FALSE(Groups(3, 2, 4).Contains(3));
}

}  // namespace
}  // namespace spinner::study
