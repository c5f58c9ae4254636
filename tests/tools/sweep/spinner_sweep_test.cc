// spinner-sweep as a user runs it: its command line, a sweep killed mid-way and rerun, and
// the same table from MPI ranks (mpirun, as root with --allow-run-as-root) as from -j 2.
#include <cstdlib>
#include <fstream>
#include <map>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/study/sweep/sweep_test_support.h"
#include "tests/test_utilities/child_process.h"
#include "tests/test_utilities/temp_dir.h"

namespace spinner {
namespace {

namespace fs = std::filesystem;
using spinner::testing::CountLog;
using spinner::testing::FakeSweep;
using spinner::testing::ReadFile;
using spinner::testing::TempDir;

const std::string kSweep = (fs::path(SPINNER_BIN_DIR) / "spinner-sweep").string();

int RunCommand(const std::string& command, const fs::path& log) {
  const int status = std::system((command + " >" + log.string() + " 2>&1").c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

std::string Mpirun(int ranks) {
  return "mpirun --allow-run-as-root --oversubscribe -np " + std::to_string(ranks) + " ";
}

// sweep.csv as rows of cells (RFC 4180 quotes understood).
std::vector<std::vector<std::string>> ReadCsv(const fs::path& file) {
  std::vector<std::vector<std::string>> rows;
  std::ifstream in(file);
  for (std::string line; std::getline(in, line);) {
    std::vector<std::string> row(1);
    bool quoted = false;
    for (std::size_t i = 0; i < line.size(); ++i) {
      const char c = line[i];
      if (quoted && c == '"' && i + 1 < line.size() && line[i + 1] == '"') {
        row.back() += '"';
        ++i;
      } else if (c == '"') {
        quoted = !quoted;
      } else if (c == ',' && !quoted) {
        row.emplace_back();
      } else {
        row.back() += c;
      }
    }
    rows.push_back(row);
  }
  return rows;
}

// The table without the columns that say where and how long (wall_s, rank, host).
std::vector<std::vector<std::string>> Figures(const fs::path& file) {
  std::vector<std::vector<std::string>> rows = ReadCsv(file), out;
  if (rows.empty()) return out;
  std::vector<bool> keep;
  for (const std::string& name : rows[0]) keep.push_back(name != "wall_s" && name != "rank" && name != "host");
  for (const auto& row : rows) {
    std::vector<std::string> kept;
    for (std::size_t i = 0; i < row.size() && i < keep.size(); ++i) {
      if (keep[i]) kept.push_back(row[i]);
    }
    out.push_back(kept);
  }
  return out;
}

std::vector<std::string> Column(const fs::path& file, const std::string& name) {
  const auto rows = ReadCsv(file);
  std::vector<std::string> values;
  if (rows.empty()) return values;
  std::size_t at = 0;
  while (at < rows[0].size() && rows[0][at] != name) ++at;
  for (std::size_t r = 1; r < rows.size(); ++r) values.push_back(at < rows[r].size() ? rows[r][at] : "");
  return values;
}

// Runs the sweep `file` under two MPI ranks into dir/mpi and with -j 2 into dir/local, and
// expects the same table of `rows` rows (header included) but for wall_s, rank and host, and the
// dir and command columns (the last two), which name the folders.
void ExpectSameTableUnderMpiAndLocally(const fs::path& file, const fs::path& dir, std::size_t rows) {
  const fs::path mpi = dir / "mpi", local = dir / "local";
  ASSERT_EQ(RunCommand(Mpirun(2) + kSweep + " " + file.string() + " --quiet --out " + mpi.string(), dir / "mpi.log"), 0)
      << ReadFile(dir / "mpi.log");
  ASSERT_EQ(RunCommand(kSweep + " " + file.string() + " -j 2 --quiet --out " + local.string(), dir / "local.log"), 0)
      << ReadFile(dir / "local.log");
  const auto a = Figures(mpi / "sweep.csv"), b = Figures(local / "sweep.csv");
  ASSERT_EQ(a.size(), rows);
  ASSERT_EQ(b.size(), rows);
  for (std::size_t r = 0; r < a.size(); ++r) {
    ASSERT_EQ(a[r].size(), b[r].size());
    for (std::size_t c = 0; c + 2 < a[r].size(); ++c) EXPECT_EQ(a[r][c], b[r][c]) << "row " << r << " column " << a[0][c];
  }
}

TEST(SpinnerSweepTest, BadCommandLinesAreOneLineErrors) {
  TempDir dir;
  const fs::path file = dir.Write("s.yaml", FakeSweep("figures: {y: y}\n"));
  const fs::path log = dir.path() / "log";
  EXPECT_EQ(RunCommand(kSweep, log), 2);
  EXPECT_EQ(ReadFile(log), "spinner-sweep: error: no sweep file (see --help)\n");
  EXPECT_EQ(RunCommand(kSweep + " " + file.string() + " -j 0", log), 2);
  EXPECT_EQ(ReadFile(log), "spinner-sweep: error: -j expects a whole number in [1, 1024], got '0' (see --help)\n");
  EXPECT_EQ(RunCommand(kSweep + " " + file.string() + " --frobnicate", log), 2);
  EXPECT_EQ(ReadFile(log), "spinner-sweep: error: unknown option '--frobnicate' (see --help)\n");
  const fs::path bad = dir.Write("bad.yaml", "study: spinner-nothing\nfigures: {y: y}\n");
  EXPECT_EQ(RunCommand(kSweep + " " + bad.string(), log), 2);
  EXPECT_NE(ReadFile(log).find("study: no executable 'spinner-nothing' beside spinner-sweep or on PATH"),
            std::string::npos)
      << ReadFile(log);
  EXPECT_EQ(RunCommand(kSweep + " --help", log), 0);
  EXPECT_NE(ReadFile(log).find("usage: spinner-sweep SWEEP.yaml"), std::string::npos);
}

TEST(SpinnerSweepTest, ListPrintsTheCommandOfEveryCase) {
  TempDir dir;
  const fs::path file = dir.Write("s.yaml", FakeSweep("grid: {x: [1, 2, 3]}\nfigures: {y: y}\n"));
  const fs::path log = dir.path() / "log";
  EXPECT_EQ(RunCommand(kSweep + " " + file.string() + " --list --out " + (dir.path() / "o").string(), log), 0);
  const std::string text = ReadFile(log);
  EXPECT_NE(text.find(std::string(SWEEP_FAKE_STUDY) + " --quiet --out " + (dir.path() / "o/cases/0002").string() +
                      " --seed 1 --set x=3\n"),
            std::string::npos)
      << text;
  EXPECT_FALSE(fs::exists(dir.path() / "o"));  // listing runs nothing
}

// Killed mid-way and rerun: the table completes, no finished case runs again, none is missing.
TEST(SpinnerSweepTest, AKilledSweepCompletesOnRerunWithNoCaseRunTwice) {
  TempDir dir;
  const fs::path log = dir.path() / "fake.log", out = dir.path() / "out";
  const fs::path file = dir.Write("s.yaml", FakeSweep("set: {log: " + log.string() + ", sleep_ms: 300}\n"
                                                      "seeds: {from: 1, count: 10}\nfigures: {y: y}\n"));
  std::map<std::string, int> finished_before;
  {
    spinner::testing::ChildProcess sweep("spinner-sweep", {file.string(), "-j", "2", "--out", out.string()},
                                         dir.path() / "first.log");
    const auto t0 = std::chrono::steady_clock::now();
    int records = 0;
    while (records < 3 && spinner::testing::SecondsSince(t0) < 60) {
      records = 0;
      for (int i = 0; i < 10; ++i) records += fs::exists(out / "cases" / ("000" + std::to_string(i)) / "case.json");
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    ASSERT_GE(records, 3);
    sweep.Signal(SIGTERM);
    ASSERT_TRUE(sweep.Wait(30));
    EXPECT_EQ(sweep.exit_status(), 130);
  }
  for (int i = 0; i < 10; ++i) {
    const std::string id = "000" + std::to_string(i);
    if (fs::exists(out / "cases" / id / "case.json")) finished_before[id] = 1;
  }
  ASSERT_LT(finished_before.size(), 10u) << "the sweep finished before it was killed";
  // Nothing of a killed case is left running: its starts equal its ends plus at most the kill.
  EXPECT_EQ(RunCommand(kSweep + " " + file.string() + " -j 2 --quiet --out " + out.string(), dir.path() / "second.log"), 0)
      << ReadFile(dir.path() / "second.log");
  const auto starts = CountLog(log, "start"), ends = CountLog(log, "end");
  EXPECT_EQ(ends.size(), 10u);
  for (const auto& [id, n] : ends) EXPECT_EQ(n, 1) << id << " ran to its end " << n << " times";
  for (const auto& [id, n] : finished_before) EXPECT_EQ(starts.at(id), 1) << id << " was finished, and ran again";
  const auto status = Column(out / "sweep.csv", "status");
  EXPECT_EQ(status, std::vector<std::string>(10, "ok"));
}

TEST(SpinnerSweepTest, MpiRanksAndLocalJobsGiveTheSameTable) {
  TempDir dir;
  const fs::path file = dir.Write("s.yaml", FakeSweep("grid: {x: [0.5, 3]}\ndraws:\n  count: 4\n  keys:\n"
                                                      "    v: {ball: 2, size: 3}\nseeds: [1, 2]\nset: {sleep_ms: 50}\n"
                                                      "figures: {y: y, norm_v: norm_v, flag: flag}\n"));
  ExpectSameTableUnderMpiAndLocally(file, dir.path(), 17);
  if (HasFatalFailure()) return;
  const auto ranks = Column(dir.path() / "mpi" / "sweep.csv", "rank");
  EXPECT_NE(std::count(ranks.begin(), ranks.end(), "0"), 0);
  EXPECT_NE(std::count(ranks.begin(), ranks.end(), "1"), 0);
}

// The CI sweep: configs/sweeps/ci.yaml (four short lemniscates with the controller's
// model drawn wrong) under two MPI ranks and under -j 2: the same figures, bit for bit.
TEST(SpinnerSweepTest, TheCiSweepGivesTheSameTableUnderMpiAndLocally) {
  TempDir dir;
  const fs::path file = fs::path(std::getenv("SPINNER_SOURCE_DIR")) / "configs/sweeps/ci.yaml";
  ExpectSameTableUnderMpiAndLocally(file, dir.path(), 5);
  if (HasFatalFailure()) return;
  // The figures are physical, a CI guard: every case tracks with no NMPC fallback. Measured RMS
  // 0.0283, 0.0255, 0.0308, 0.0270 m; the bound is about twice the largest.
  for (const std::string& v : Column(dir.path() / "local" / "sweep.csv", "rms_m")) EXPECT_LT(std::stod(v), 0.06);
  for (const std::string& v : Column(dir.path() / "local" / "sweep.csv", "nmpc_failures")) EXPECT_EQ(v, "0");
}

}  // namespace
}  // namespace spinner
