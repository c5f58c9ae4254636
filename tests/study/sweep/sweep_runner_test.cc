#include "spinner/study/sweep/sweep_runner.h"

#include <condition_variable>
#include <deque>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "tests/study/sweep/sweep_test_support.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/temp_dir.h"

namespace spinner::study::sweep {
namespace {

using spinner::testing::CountLog;
using spinner::testing::FakeSweep;
using spinner::testing::TempDir;

SweepRunOptions Local(const std::filesystem::path& out, int jobs) { return {out, SWEEP_FAKE_STUDY, jobs, false, 0}; }

TEST(SweepRunnerTest, RunsEveryCaseOnceAndRecordsIt) {
  TempDir dir;
  const std::filesystem::path log = dir.path() / "log";
  const SweepSpec spec = SweepSpec::Parse(
      FakeSweep("set: {log: " + log.string() + "}\ngrid: {x: [1, 2, 3]}\nseeds: [1, 2]\nfigures: {y: y}\n"), "s");
  SweepRunner runner(spec, Local(dir.path() / "out", 2));
  const SweepRunStats stats = runner.Coordinate(nullptr);
  EXPECT_EQ(stats.total, 6);
  EXPECT_EQ(stats.ran, 6);
  EXPECT_EQ(stats.failed, 0);
  EXPECT_FALSE(stats.interrupted);
  for (const SweepCase& c : runner.cases()) {
    const std::optional<CaseOutcome> o = ReadCaseRecord(runner.CaseDir(c));
    ASSERT_TRUE(o) << c.id;
    EXPECT_TRUE(o->ok()) << o->Status();
    EXPECT_EQ(o->args, c.Arguments(spec, runner.CaseDir(c)));
    // The case's own figure: y = x * seed.
    EXPECT_EQ(ReadJsonNumber(runner.CaseDir(c) / "results.json", "y"), c.grid[0].numbers[0] * static_cast<double>(c.seed));
  }
  for (const auto& [id, n] : CountLog(log, "end")) EXPECT_EQ(n, 1) << id;
  EXPECT_EQ(CountLog(log, "end").size(), 6u);
}

TEST(SweepRunnerTest, ACrashOrAFailureIsRecordedAndLosesNothingElse) {
  TempDir dir;
  const SweepSpec spec = SweepSpec::Parse(
      FakeSweep("grid: {mode: [ok, crash, exit3, no_results, ok]}\nfigures: {y: y}\n"), "s");
  SweepRunner runner(spec, Local(dir.path() / "out", 2));
  const SweepRunStats stats = runner.Coordinate(nullptr);
  EXPECT_EQ(stats.ran, 5);
  EXPECT_EQ(stats.failed, 3);
  const auto outcome = [&](int i) { return *ReadCaseRecord(runner.CaseDir(runner.cases()[static_cast<size_t>(i)])); };
  EXPECT_EQ(outcome(0).Status(), "ok");
  EXPECT_EQ(outcome(1).signal, 11);
  EXPECT_EQ(outcome(1).Status().rfind("signal 11", 0), 0u);
  EXPECT_NE(outcome(1).stderr_tail.find("fake: about to crash"), std::string::npos) << outcome(1).stderr_tail;
  EXPECT_EQ(outcome(2).Status(), "exit 3");
  EXPECT_EQ(outcome(2).stderr_tail, "fake: giving up with status 3");
  EXPECT_EQ(outcome(3).Status(), "no results.json");
  EXPECT_TRUE(outcome(4).ok());
}

TEST(SweepRunnerTest, AConfigurationErrorStopsTheSweepAndIsNotRecorded) {
  TempDir dir;
  const SweepSpec spec = SweepSpec::Parse(FakeSweep("set: {mode: config_error}\ngrid: {x: [1, 2, 3]}\nfigures: {y: y}\n"), "s");
  SweepRunner runner(spec, Local(dir.path() / "out", 1));
  EXPECT_MESSAGE(runner.Coordinate(nullptr), "case 0000 stopped the sweep with a configuration error",
                 "config key 'mode'", "is config_error, as asked");
  for (const SweepCase& c : runner.cases()) EXPECT_FALSE(ReadCaseRecord(runner.CaseDir(c))) << c.id;
}

TEST(SweepRunnerTest, ARerunSkipsTheFinishedCases) {
  TempDir dir;
  const std::filesystem::path log = dir.path() / "log";
  const SweepSpec spec =
      SweepSpec::Parse(FakeSweep("set: {log: " + log.string() + "}\nseeds: {from: 1, count: 4}\nfigures: {y: y}\n"), "s");
  SweepRunner(spec, Local(dir.path() / "out", 2)).Coordinate(nullptr);
  // One case lost its record (as if the sweep had been killed while it ran).
  SweepRunner runner(spec, Local(dir.path() / "out", 2));
  std::filesystem::remove(runner.CaseDir(runner.cases()[2]) / "case.json");
  const SweepRunStats stats = runner.Coordinate(nullptr);
  EXPECT_EQ(stats.skipped, 3);
  EXPECT_EQ(stats.ran, 1);
  const auto starts = CountLog(log, "start");
  EXPECT_EQ(starts.at("0000"), 1);
  EXPECT_EQ(starts.at("0002"), 2);
}

TEST(SweepRunnerTest, AFolderOfAnotherSweepIsRefused) {
  TempDir dir;
  SweepRunner(SweepSpec::Parse(FakeSweep("grid: {x: [1, 2]}\nfigures: {y: y}\n"), "s"), Local(dir.path(), 1))
      .Coordinate(nullptr);
  SweepRunner other(SweepSpec::Parse(FakeSweep("grid: {x: [5, 2]}\nfigures: {y: y}\n"), "s"), Local(dir.path(), 1));
  EXPECT_MESSAGE(other.Coordinate(nullptr), "cases/0000 holds another sweep's case", "x=1", "x=5",
                 "use another --out");
}

TEST(SweepRunnerTest, AnExecutableThatCannotStartIsAnError) {
  TempDir dir;
  const SweepSpec spec = SweepSpec::Parse("study: x\nfigures: {y: y}\n", "s");
  SweepRunner runner(spec, {dir.path(), (dir.path() / "missing").string(), 1, false, 0});
  EXPECT_MESSAGE(runner.Coordinate(nullptr), "cannot run", "missing", "No such file or directory");
}

// The coordinator's protocol without MPI: a worker thread behind an in-process link. The
// worker asks, runs, reports; the coordinator hands out the next case to whoever asks.
class Channel {
 public:
  void Put(std::string m) {
    std::lock_guard<std::mutex> lock(mu_);
    q_.push_back(std::move(m));
    cv_.notify_all();
  }
  bool TryGet(std::string* m) {
    std::lock_guard<std::mutex> lock(mu_);
    if (q_.empty()) return false;
    *m = std::move(q_.front());
    q_.pop_front();
    return true;
  }
  std::string Get() {
    std::unique_lock<std::mutex> lock(mu_);
    cv_.wait(lock, [&] { return !q_.empty(); });
    std::string m = std::move(q_.front());
    q_.pop_front();
    return m;
  }

 private:
  std::mutex mu_;
  std::condition_variable cv_;
  std::deque<std::string> q_;
};

class ThreadWorkers final : public WorkerLink {
 public:
  ThreadWorkers(Channel* requests, Channel* assignments) : requests_(requests), assignments_(assignments) {}
  int num_workers() const override { return 1; }
  bool Poll(int* rank, std::optional<CaseOutcome>* finished) override {
    std::string m;
    if (!requests_->TryGet(&m)) return false;
    *rank = 1;
    if (m.empty()) {
      finished->reset();
    } else {
      *finished = CaseOutcome::FromJson(m, "worker");
    }
    return true;
  }
  void Assign(int, int index) override {
    assignments_->Put(std::to_string(index));
    assigned.push_back(index);
  }
  std::vector<int> assigned;

 private:
  Channel *requests_, *assignments_;
};

class ThreadCoordinator final : public CoordinatorLink {
 public:
  ThreadCoordinator(Channel* requests, Channel* assignments) : requests_(requests), assignments_(assignments) {}
  int Next(const std::optional<CaseOutcome>& finished) override {
    requests_->Put(finished ? finished->ToJson() : std::string());
    return std::stoi(assignments_->Get());
  }

 private:
  Channel *requests_, *assignments_;
};

TEST(SweepRunnerTest, WorkersTakeTheNextCaseWhenTheyAreFree) {
  TempDir dir;
  const std::filesystem::path log = dir.path() / "log";
  // Case 0 is slow: while the coordinator's own slot runs it, the worker takes the rest.
  const SweepSpec spec = SweepSpec::Parse(
      FakeSweep("set: {log: " + log.string() + "}\ngrid: {sleep_ms: [1500, 10, 10, 10, 10, 10]}\nfigures: {y: y}\n"), "s");
  Channel requests, assignments;
  ThreadWorkers workers(&requests, &assignments);
  SweepRunner worker_runner(spec, {dir.path() / "out", SWEEP_FAKE_STUDY, 1, false, 1});
  std::thread worker([&] {
    ThreadCoordinator link(&requests, &assignments);
    worker_runner.Work(&link);
  });
  SweepRunner runner(spec, Local(dir.path() / "out", 1));
  const SweepRunStats stats = runner.Coordinate(&workers);
  worker.join();
  EXPECT_EQ(stats.ran, 6);
  EXPECT_EQ(workers.assigned.back(), -1);  // told to stop
  int by_worker = 0;
  for (const SweepCase& c : runner.cases()) {
    const CaseOutcome o = *ReadCaseRecord(runner.CaseDir(c));
    EXPECT_TRUE(o.ok()) << c.id;
    by_worker += o.rank == 1;
  }
  EXPECT_EQ(ReadCaseRecord(runner.CaseDir(runner.cases()[0]))->rank, 0);
  EXPECT_EQ(by_worker, 5);  // a static split would have given it 3
  for (const auto& [id, n] : CountLog(log, "end")) EXPECT_EQ(n, 1) << id;
}

}  // namespace
}  // namespace spinner::study::sweep
