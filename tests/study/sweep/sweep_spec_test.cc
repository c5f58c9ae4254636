#include "spinner/study/sweep/sweep_spec.h"

#include <cmath>
#include <set>

#include <gtest/gtest.h>

#include "tests/test_utilities/expect_message.h"

namespace spinner::study::sweep {
namespace {

constexpr const char* kFull = R"(study: spinner-track
args: [--config, extra.yaml]
set:
  study.trials: 1
grid:
  study.peak_speed_m_s: [1.0, 2.0]
  controller.indi.enabled: [true, false]
draws:
  count: 3
  seed: 7
  keys:
    controller.model_error.mass: {uniform: [0.85, 1.15]}
    controller.model_error.com_offset_m: {ball: 0.01, size: 3}
seeds: {from: 5, count: 2}
repeat: 2
figures:
  rms_m: rms_error_m.0
  best: {path: score, worst: min}
)";

std::string Error(const std::string& yaml) {
  try {
    SweepSpec::Parse(yaml, "s.yaml");
  } catch (const SweepError& e) {
    return e.what();
  }
  return "no error";
}

TEST(SweepSpecTest, ParsesEveryPart) {
  const SweepSpec s = SweepSpec::Parse(kFull, "s.yaml");
  EXPECT_EQ(s.study, "spinner-track");
  EXPECT_EQ(s.args, (std::vector<std::string>{"--config", "extra.yaml"}));
  ASSERT_EQ(s.set.size(), 1u);
  EXPECT_EQ(s.set[0].second, "1");
  ASSERT_EQ(s.grid.size(), 2u);
  EXPECT_EQ(s.grid[1].second, (std::vector<std::string>{"true", "false"}));
  EXPECT_EQ(s.draws, 3);
  EXPECT_EQ(s.draw_seed, 7u);
  EXPECT_EQ(s.seeds, (std::vector<std::uint64_t>{5, 6}));
  EXPECT_EQ(s.repeat, 2);
  ASSERT_EQ(s.figures.size(), 2u);
  EXPECT_TRUE(s.figures[0].worst_is_max);
  EXPECT_FALSE(s.figures[1].worst_is_max);
  // 4 cells x 3 draws x 2 seeds x 2 repeats.
  EXPECT_EQ(s.num_cells(), 4);
  EXPECT_EQ(s.num_cases(), 48);
}

TEST(SweepSpecTest, ExpandsCellsDrawsSeedsRepeatsInThatNesting) {
  const SweepSpec s = SweepSpec::Parse(kFull, "s.yaml");
  const std::vector<SweepCase> cases = ExpandCases(s);
  ASSERT_EQ(cases.size(), 48u);
  EXPECT_EQ(cases[0].id, "0000");
  EXPECT_EQ(cases[47].id, "0047");
  // The last grid key varies fastest; within a cell draws, then seeds, then repeats.
  EXPECT_EQ(CellLabel(s, cases[0]), "study.peak_speed_m_s=1.0, controller.indi.enabled=true");
  EXPECT_EQ(CellLabel(s, cases[12]), "study.peak_speed_m_s=1.0, controller.indi.enabled=false");
  EXPECT_EQ(CellLabel(s, cases[24]), "study.peak_speed_m_s=2.0, controller.indi.enabled=true");
  EXPECT_EQ(cases[1].repeat, 1);
  EXPECT_EQ(cases[2].seed, 6u);
  EXPECT_EQ(cases[4].draw, 1);
  // A draw's values are the same in every cell, seed and repeat.
  EXPECT_EQ(cases[4].drawn[0].text, cases[4 + 12].drawn[0].text);
  EXPECT_EQ(cases[4].drawn[0].text, cases[5].drawn[0].text);
  EXPECT_NE(cases[0].drawn[0].text, cases[4].drawn[0].text);

  const std::vector<std::string> args = cases[0].Arguments(s, "/o/cases/0000");
  const std::vector<std::string> head{"--quiet", "--out", "/o/cases/0000", "--seed", "5", "--config", "extra.yaml",
                                      "--set", "study.trials=1", "--set", "study.peak_speed_m_s=1.0",
                                      "--set", "controller.indi.enabled=true", "--set"};
  ASSERT_GT(args.size(), head.size());
  EXPECT_EQ(std::vector<std::string>(args.begin(), args.begin() + static_cast<long>(head.size())), head);
  EXPECT_EQ(args.back().rfind("controller.model_error.com_offset_m=[", 0), 0u) << args.back();
}

TEST(SweepSpecTest, PerDrawSeedsGiveEachDrawItsOwnSeed) {
  const std::vector<SweepCase> cases = ExpandCases(SweepSpec::Parse(
      "study: s\nfigures: {f: f}\ngrid: {g: [1, 2]}\ndraws: {count: 3, keys: {a: {uniform: [0, 1]}}}\n"
      "seeds: {from: 10, per_draw: true}\n", "s"));
  ASSERT_EQ(cases.size(), 6u);
  for (const SweepCase& c : cases) EXPECT_EQ(c.seed, 10u + static_cast<std::uint64_t>(c.draw)) << c.id;
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\nseeds: {from: 1, per_draw: true}\n"), "s.yaml:3: seeds.per_draw: needs draws");
}

TEST(SweepSpecTest, DrawsDependOnSeedDrawAndKeyOnly) {
  const std::string base = "study: s\nfigures: {f: f}\ndraws:\n  count: 5\n  seed: 3\n  keys:\n"
                           "    a: {uniform: [0, 1]}\n";
  const std::vector<SweepCase> one = ExpandCases(SweepSpec::Parse(base, "s"));
  // Another key beside it, and more draws: a's first five values stay.
  const std::vector<SweepCase> two =
      ExpandCases(SweepSpec::Parse("study: s\nfigures: {f: f}\ndraws:\n  count: 8\n  seed: 3\n  keys:\n"
                                   "    b: {normal: [0, 1]}\n    a: {uniform: [0, 1]}\n", "s"));
  for (int d = 0; d < 5; ++d) EXPECT_EQ(one[static_cast<size_t>(d)].drawn[0].text, two[static_cast<size_t>(d)].drawn[1].text);
  // Another seed, other values.
  const std::vector<SweepCase> other = ExpandCases(SweepSpec::Parse(
      "study: s\nfigures: {f: f}\ndraws:\n  count: 5\n  seed: 4\n  keys:\n    a: {uniform: [0, 1]}\n", "s"));
  EXPECT_NE(one[0].drawn[0].text, other[0].drawn[0].text);
}

// The distributions against their closed-form moments, over 4000 draws (deterministic: the
// draws are a function of the seed, so the bounds hold or fail on every run alike).
TEST(SweepSpecTest, DistributionsHaveTheirMoments) {
  const SweepSpec s = SweepSpec::Parse(R"(study: s
figures: {f: f}
draws:
  count: 4000
  keys:
    u: {uniform: [2, 4]}
    n: {normal: [1, 0.5]}
    l: {log_uniform: [0.01, 1]}
    c: {choice: [a, b, c]}
    ball: {ball: 2, size: 3}
    vec: {uniform: [-1, 1], size: 2}
)", "s");
  const std::vector<SweepCase> cases = ExpandCases(s);
  double su = 0, sn = 0, snn = 0, sl = 0, sr3 = 0, sv = 0;
  std::set<std::string> choices;
  double lo = 1e9, hi = -1e9, max_r = 0;
  for (const SweepCase& c : cases) {
    const double u = c.drawn[0].numbers[0], n = c.drawn[1].numbers[0], l = c.drawn[2].numbers[0];
    lo = std::min(lo, u);
    hi = std::max(hi, u);
    su += u;
    sn += n;
    snn += n * n;
    sl += std::log10(l);
    EXPECT_GE(l, 0.01);
    EXPECT_LE(l, 1.0);
    choices.insert(c.drawn[3].text);
    ASSERT_EQ(c.drawn[4].numbers.size(), 3u);
    double r2 = 0;
    for (double x : c.drawn[4].numbers) r2 += x * x;
    const double r = std::sqrt(r2);
    max_r = std::max(max_r, r);
    sr3 += std::pow(r / 2.0, 3);  // uniform in the ball: (r/R)^3 ~ U(0, 1)
    ASSERT_EQ(c.drawn[5].numbers.size(), 2u);
    sv += c.drawn[5].numbers[0];
  }
  const double N = static_cast<double>(cases.size());
  EXPECT_GE(lo, 2.0);
  EXPECT_LE(hi, 4.0);
  EXPECT_NEAR(su / N, 3.0, 0.05);                 // sigma of the mean: 0.577 / sqrt(4000) = 0.009
  EXPECT_NEAR(sn / N, 1.0, 0.04);                 // 0.5 / 63 = 0.008
  EXPECT_NEAR(std::sqrt(snn / N - (sn / N) * (sn / N)), 0.5, 0.03);
  EXPECT_NEAR(sl / N, -1.0, 0.05);                // log10 uniform on [-2, 0]
  EXPECT_EQ(choices, (std::set<std::string>{"a", "b", "c"}));
  EXPECT_LE(max_r, 2.0);
  EXPECT_NEAR(sr3 / N, 0.5, 0.03);
  EXPECT_NEAR(sv / N, 0.0, 0.05);
}

TEST(SweepSpecTest, NumbersReadBackExactly) {
  for (double x : {0.1, 1.0 / 3.0, 1e-300, 123456789.125, -2.5}) {
    EXPECT_EQ(std::strtod(FormatNumber(x).c_str(), nullptr), x);
  }
  EXPECT_EQ(FormatNumber(0.1), "0.1");
}

TEST(SweepSpecTest, FigurePathsTakeTheCasesValues) {
  const SweepSpec s = SweepSpec::Parse(
      "study: s\nset: {fixed: abc}\ngrid: {study.method: [cvode, rk4]}\nfigures:\n  e: p.{study.method}.{fixed}.0\n", "s");
  const std::vector<SweepCase> cases = ExpandCases(s);
  EXPECT_EQ(ExpandFigurePath(s.figures[0].path, cases[1], s), "p.rk4.abc.0");
  EXPECT_MESSAGE(ExpandFigurePath("p.{nope}", cases[0], s), "{nope} is not a key of the sweep");
}

TEST(SweepSpecTest, ErrorsNameTheFileLineAndKey) {
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\ngridd: {a: [1]}\n"), "s.yaml:3: gridd: unknown key; did you mean 'grid'?");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\ndraws:\n  count: 2\n  keys:\n    a: {uniforn: [0, 1]}\n"),
            "s.yaml:6: draws.keys.a: unknown distribution 'uniforn'; did you mean 'uniform'? "
            "(uniform, normal, log_uniform, choice, ball; and size)");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\nset: {a: 1}\ngrid: {a: [1, 2]}\n"),
            "s.yaml:4: a: is given twice (in set, grid or draws)");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\ndraws: {count: 2, keys: {a: {normal: [0, -1]}}}\n"),
            "s.yaml:3: draws.keys.a: normal's sigma must be >= 0");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\ndraws: {count: 2, keys: {a: {uniform: [1, 0]}}}\n"),
            "s.yaml:3: draws.keys.a: uniform needs lo <= hi");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\ndraws: {count: 2, keys: {a: {ball: 1}}}\n"),
            "s.yaml:3: draws.keys.a: ball needs size (its dimension)");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\ngrid: {a: []}\n"), "s.yaml:3: grid.a: expects a non-empty list of values");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\nseeds: [1, 2.5]\n"),
            "s.yaml:3: seeds: expects an integer in [0, 9007199254740992], got '2.5'");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\nrepeat: 0\n"), "s.yaml:3: repeat: expects an integer in [1, 10000], got '0'");
  EXPECT_EQ(Error("study: s\n"), "s.yaml: figures: missing (name the results.json values to gather)");
  EXPECT_EQ(Error("figures: {f: f}\n"), "s.yaml: study: missing (the study executable, e.g. spinner-track)");
  EXPECT_EQ(Error("study: s\nfigures: {f: f}\nset: {'a b': 1}\n"),
            "s.yaml:3: a b: is not a config key (dotted names of letters, digits, '_' and '-')");
  EXPECT_EQ(Error("study: [s\n").rfind("s.yaml:", 0), 0u);
}

}  // namespace
}  // namespace spinner::study::sweep
