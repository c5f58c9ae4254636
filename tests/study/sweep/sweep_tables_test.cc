#include "spinner/study/sweep/sweep_tables.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/study/sweep/sweep_test_support.h"
#include "tests/test_utilities/temp_dir.h"

namespace spinner::study::sweep {
namespace {

using nlohmann::json;
using spinner::testing::FakeSweep;
using spinner::testing::TempDir;

json ReadJson(const std::filesystem::path& p) {
  std::ifstream in(p);
  return json::parse(in);
}

std::vector<std::string> Lines(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

TEST(SweepTablesTest, SpearmanMatchesItsDefinition) {
  EXPECT_DOUBLE_EQ(SpearmanCorrelation({1, 2, 3, 4}, {10, 20, 30, 1000}), 1.0);
  EXPECT_DOUBLE_EQ(SpearmanCorrelation({1, 2, 3, 4}, {4, 3, 2, 1}), -1.0);
  // Ties take their average rank: y's ranks 0, 1, 2.5, 4, 2.5 -> 8 / sqrt(10 * 9.5).
  EXPECT_NEAR(SpearmanCorrelation({1, 2, 3, 4, 5}, {5, 6, 7, 8, 7}), 8.0 / std::sqrt(95.0), 1e-15);
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1, 2}, {1, 2})));
  EXPECT_TRUE(std::isnan(SpearmanCorrelation({1, 1, 1}, {1, 2, 3})));
}

// y = x * seed over seeds 1..5 in each cell: the cell's statistics in closed form.
TEST(SweepTablesTest, SummaryHoldsEachCellsQuantilesAndWorstCase) {
  TempDir dir;
  const SweepSpec spec = SweepSpec::Parse(
      FakeSweep("grid: {x: [1, 2]}\nseeds: {from: 1, count: 5}\nfigures:\n  y: y\n  low: {path: y, worst: min}\n"
                "  missing: nothing.here\n"),
      "s");
  SweepRunner runner(spec, {dir.path(), SWEEP_FAKE_STUDY, 2, false, 0});
  const SweepRunStats stats = runner.Coordinate(nullptr);
  const SweepTotals totals = WriteSweepTables(spec, runner.cases(), dir.path(), SWEEP_FAKE_STUDY, &stats);
  EXPECT_EQ(totals.ok, 10);
  const json s = ReadJson(dir.path() / "summary.json");
  ASSERT_EQ(s["cells"].size(), 2u);
  for (int cell = 0; cell < 2; ++cell) {
    const double x = cell + 1.0;
    const json& y = s["cells"][cell]["figures"]["y"];
    EXPECT_EQ(s["cells"][cell]["label"], "x=" + std::to_string(cell + 1));
    EXPECT_EQ(y["count"], 5);
    EXPECT_DOUBLE_EQ(y["mean"].get<double>(), 3 * x);
    EXPECT_DOUBLE_EQ(y["median"].get<double>(), 3 * x);
    EXPECT_DOUBLE_EQ(y["p05"].get<double>(), 1.2 * x);
    EXPECT_DOUBLE_EQ(y["p95"].get<double>(), 4.8 * x);
    EXPECT_DOUBLE_EQ(y["worst"]["value"].get<double>(), 5 * x);
    EXPECT_EQ(y["worst"]["case"], cell == 0 ? "0004" : "0009");
    EXPECT_EQ(y["worst"]["dir"], cell == 0 ? "cases/0004" : "cases/0009");
    EXPECT_DOUBLE_EQ(s["cells"][cell]["figures"]["low"]["worst"]["value"].get<double>(), x);
    EXPECT_EQ(s["cells"][cell]["figures"]["missing"]["count"], 0);
  }
  const std::vector<std::string> csv = Lines(dir.path() / "sweep.csv");
  ASSERT_EQ(csv.size(), 11u);
  EXPECT_EQ(csv[0], "case,cell,draw,seed,repeat,x,status,wall_s,rank,host,y,low,missing,dir,command");
  EXPECT_EQ(csv[3].substr(0, 17), "0002,0,,3,0,1,ok,");
  EXPECT_NE(csv[3].find(",3,3,,cases/0002,"), std::string::npos) << csv[3];
  EXPECT_NE(csv[3].find(" --seed 3 --set x=1"), std::string::npos) << csv[3];
  // The sweep's results.json lists its figures for tools/plot_study.py.
  const json r = ReadJson(dir.path() / "results.json");
  EXPECT_EQ(r["study"], "sweep");
  EXPECT_EQ(r["ok"], 10);
  bool cdf = false, scatter = false;
  for (const json& f : r["figures"]) {
    cdf = cdf || (f["file"] == "cdf_y.png" && f["kind"] == "cdf");
    scatter = scatter || (f["file"] == "y_vs_x.png" && f["kind"] == "scatter" && f["x"] == "x");
  }
  EXPECT_TRUE(cdf);
  EXPECT_TRUE(scatter);
}

// A drawn vector key whose norm is the figure: the sensitivity finds it, exactly.
TEST(SweepTablesTest, SensitivityNamesTheKeyTheWorstCasesShare) {
  TempDir dir;
  const SweepSpec spec = SweepSpec::Parse(FakeSweep("draws:\n  count: 20\n  keys:\n    v: {ball: 1, size: 3}\n"
                                                    "    x: {uniform: [1, 2]}\nfigures: {norm_v: norm_v}\n"),
                                          "s");
  SweepRunner runner(spec, {dir.path(), SWEEP_FAKE_STUDY, 2, false, 0});
  runner.Coordinate(nullptr);
  WriteSweepTables(spec, runner.cases(), dir.path(), SWEEP_FAKE_STUDY, nullptr);
  const json s = ReadJson(dir.path() / "summary.json");
  const json& sens = s["cells"][0]["sensitivity"]["norm_v"];
  EXPECT_DOUBLE_EQ(sens["|v|"]["spearman"].get<double>(), 1.0);
  // The worst tenth are the two largest |v|: ranks 19 and 18 of 0..19.
  EXPECT_DOUBLE_EQ(sens["|v|"]["worst_rank"].get<double>(), (19.0 + 18.0) / (2 * 19.0));
  EXPECT_LT(std::abs(sens["x"]["spearman"].get<double>()), 0.9);
  const std::vector<std::string> csv = Lines(dir.path() / "sweep.csv");
  EXPECT_EQ(csv[0].substr(0, 43), "case,cell,draw,seed,repeat,v[0],v[1],v[2],|");
}

TEST(SweepTablesTest, CasesNotRunAndFailedAreInTheTable) {
  TempDir dir;
  const SweepSpec spec = SweepSpec::Parse(FakeSweep("grid: {mode: [ok, exit3, ok]}\nfigures: {y: y}\n"), "s");
  SweepRunner runner(spec, {dir.path(), SWEEP_FAKE_STUDY, 1, false, 0});
  runner.Coordinate(nullptr);
  std::filesystem::remove(runner.CaseDir(runner.cases()[2]) / "case.json");
  const SweepTotals totals = WriteSweepTables(spec, runner.cases(), dir.path(), SWEEP_FAKE_STUDY, nullptr);
  EXPECT_EQ(totals.ok, 1);
  EXPECT_EQ(totals.failed, 1);
  EXPECT_EQ(totals.not_run, 1);
  const std::vector<std::string> csv = Lines(dir.path() / "sweep.csv");
  EXPECT_NE(csv[2].find(",exit 3,"), std::string::npos) << csv[2];
  EXPECT_NE(csv[3].find(",not run,"), std::string::npos) << csv[3];
  const json s = ReadJson(dir.path() / "summary.json");
  ASSERT_EQ(s["cells"][1]["failed"].size(), 1u);
  EXPECT_EQ(s["cells"][1]["failed"][0]["status"], "exit 3");
  EXPECT_EQ(s["cells"][1]["failed"][0]["stderr_tail"], "fake: giving up with status 3");
}

}  // namespace
}  // namespace spinner::study::sweep
