#include "spinner/study/sweep/sweep_runner.h"

#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <deque>
#include <fstream>
#include <thread>

#include <unistd.h>

#include "spinner/study/progress_bar.h"
#include "spinner/study/sweep/case_process.h"

namespace spinner::study::sweep {
namespace {

volatile std::sig_atomic_t g_stop = 0;

constexpr auto kPollPeriod = std::chrono::milliseconds(2);

// Cases done and failed, and the time left, on stderr: redrawn in place on a terminal, one
// line per finished case otherwise (a batch job's log).
class SweepProgress {
 public:
  SweepProgress(int total, int skipped, bool enabled)
      : total_(total), done_(skipped), skipped_(skipped), enabled_(enabled), tty_(::isatty(STDERR_FILENO) == 1),
        start_s_(SteadySeconds()) {
    if (enabled_ && skipped_ > 0) std::fprintf(stderr, "sweep: %d of %d cases already finished\n", skipped_, total_);
  }
  ~SweepProgress() {
    if (enabled_ && tty_ && drawn_) std::fprintf(stderr, "\n");
  }
  void Finished(const CaseOutcome& o) {
    ++done_;
    if (!o.ok()) ++failed_;
    if (!enabled_) return;
    const double wall = SteadySeconds() - start_s_;
    const int ran = done_ - skipped_, left = total_ - done_;
    const std::string eta = ran > 0 && left > 0 ? "  ETA " + FormatDuration(wall / ran * left) : "";
    char line[256];
    std::snprintf(line, sizeof(line), "sweep: %d/%d cases done, %d failed  wall %s%s", done_, total_, failed_,
                  FormatDuration(wall).c_str(), eta.c_str());
    if (tty_) {
      std::fprintf(stderr, "\r%s\033[K", line);
      drawn_ = true;
    } else {
      std::fprintf(stderr, "%s  (case %s: %s, %.1f s, rank %d)\n", line, o.id.c_str(), o.Status().c_str(), o.wall_s,
                   o.rank);
    }
    if (tty_ && !o.ok()) {
      std::fprintf(stderr, "\r\033[Ksweep: case %s failed: %s\n", o.id.c_str(), o.Status().c_str());
      std::fprintf(stderr, "%s", line);
    }
    std::fflush(stderr);
  }
  int failed() const { return failed_; }

 private:
  int total_, done_, skipped_, failed_ = 0;
  bool enabled_, tty_, drawn_ = false;
  double start_s_;
};

std::string LastLine(const std::string& text) {
  const std::size_t nl = text.rfind('\n');
  return nl == std::string::npos ? text : text.substr(nl + 1);
}

}  // namespace

void RequestStop() { g_stop = 1; }
bool StopRequested() { return g_stop != 0; }

CaseOutcome MakeOutcome(const SweepCase& c, const std::vector<std::string>& args, int exit_status, int signal,
                        double wall_s, const std::filesystem::path& dir, int rank) {
  CaseOutcome o;
  o.index = c.index;
  o.id = c.id;
  o.args = args;
  o.exit_status = exit_status;
  o.signal = signal;
  o.wall_s = wall_s;
  o.results = std::filesystem::exists(dir / "results.json");
  o.host = HostName();
  o.rank = rank;
  o.stderr_tail = TailOfFile(dir / "stderr.txt");
  return o;
}

SweepRunner::SweepRunner(SweepSpec spec, SweepRunOptions options)
    : spec_(std::move(spec)), options_(std::move(options)), cases_(ExpandCases(spec_)) {
  if (options_.jobs < 1) throw SweepError("-j must be at least 1");
}

std::filesystem::path SweepRunner::CaseDir(const SweepCase& c) const { return options_.out_dir / "cases" / c.id; }

CaseProcess SweepRunner::Launch(const SweepCase& c, std::vector<std::string>* args) const {
  const std::filesystem::path dir = CaseDir(c);
  std::filesystem::create_directories(dir);
  *args = c.Arguments(spec_, dir);
  return CaseProcess::Start(options_.executable, *args, dir / "stdout.txt", dir / "stderr.txt");
}

CaseOutcome SweepRunner::RunBlocking(const SweepCase& c) {
  const std::filesystem::path dir = CaseDir(c);
  std::vector<std::string> args;
  CaseProcess p = Launch(c, &args);
  while (!p.Poll()) {
    if (StopRequested()) {
      p.Kill();
      break;
    }
    std::this_thread::sleep_for(kPollPeriod);
  }
  return MakeOutcome(c, args, p.exit_status(), p.signal(), p.wall_s(), dir, options_.rank);
}

SweepRunStats SweepRunner::Coordinate(WorkerLink* workers) {
  const double start_s = SteadySeconds();
  SweepRunStats stats;
  stats.total = static_cast<int>(cases_.size());
  std::filesystem::create_directories(options_.out_dir / "cases");

  // Which cases are finished (and are they this sweep's?).
  std::deque<int> queue;
  for (const SweepCase& c : cases_) {
    const std::optional<CaseOutcome> record = ReadCaseRecord(CaseDir(c));
    if (!record) {
      queue.push_back(c.index);
      continue;
    }
    const std::vector<std::string> args = c.Arguments(spec_, CaseDir(c));
    if (record->args != args) {
      std::string was, now;
      for (const std::string& a : record->args) was += " " + a;
      for (const std::string& a : args) now += " " + a;
      throw SweepError(CaseDir(c).string() + " holds another sweep's case (its arguments were" + was +
                       "; this sweep's are" + now + "): use another --out, or remove the folder");
    }
    ++stats.skipped;
  }

  SweepProgress progress(stats.total, stats.skipped, options_.progress);
  const auto record = [&](const CaseOutcome& o) {
    if (o.exit_status == 2) {  // the studies' configuration error: every case would fail so
      throw SweepError("case " + o.id + " stopped the sweep with a configuration error: " +
                       LastLine(o.stderr_tail) + " (its full stderr: " + (CaseDir(cases_[static_cast<std::size_t>(o.index)]) / "stderr.txt").string() + ")");
    }
    WriteCaseRecord(CaseDir(cases_[static_cast<std::size_t>(o.index)]), o);
    ++stats.ran;
    progress.Finished(o);
  };

  struct Running {
    int index;
    std::vector<std::string> args;
    CaseProcess process;
  };
  std::vector<Running> running;
  int active_workers = workers != nullptr ? workers->num_workers() : 0;
  int remote_busy = 0;
  const auto stop_all = [&] {
    for (Running& r : running) r.process.Kill();
    running.clear();
  };
  try {
    while (!queue.empty() || !running.empty() || remote_busy > 0 || active_workers > 0) {
      if (StopRequested()) {
        stats.interrupted = true;
        queue.clear();
        stop_all();
        break;  // the workers are stopped by the same signal (mpirun forwards it)
      }
      bool progressed = false;
      for (std::size_t i = 0; i < running.size();) {
        if (!running[i].process.Poll()) {
          ++i;
          continue;
        }
        const SweepCase& c = cases_[static_cast<std::size_t>(running[i].index)];
        Running done = std::move(running[i]);
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(i));
        if (!stats.interrupted) {
          record(MakeOutcome(c, done.args, done.process.exit_status(), done.process.signal(), done.process.wall_s(),
                             CaseDir(c), options_.rank));
        }
        progressed = true;
      }
      while (static_cast<int>(running.size()) < options_.jobs && !queue.empty()) {
        const SweepCase& c = cases_[static_cast<std::size_t>(queue.front())];
        queue.pop_front();
        std::vector<std::string> args;
        CaseProcess p = Launch(c, &args);
        running.push_back({c.index, std::move(args), std::move(p)});
        progressed = true;
      }
      if (workers != nullptr) {
        int rank = 0;
        std::optional<CaseOutcome> finished;
        while (workers->Poll(&rank, &finished)) {
          progressed = true;
          if (finished) {
            --remote_busy;
            if (!stats.interrupted) record(*finished);
          }
          if (!queue.empty() && !stats.interrupted) {
            workers->Assign(rank, queue.front());
            queue.pop_front();
            ++remote_busy;
          } else {
            workers->Assign(rank, -1);
            --active_workers;
          }
        }
      }
      if (!progressed) std::this_thread::sleep_for(kPollPeriod);
    }
  } catch (...) {
    stop_all();
    // Let the workers go: each is told to stop at its next request.
    if (workers != nullptr) {
      int rank = 0;
      std::optional<CaseOutcome> finished;
      const double deadline = SteadySeconds() + 5.0;
      while (active_workers > 0 && SteadySeconds() < deadline) {
        if (workers->Poll(&rank, &finished)) {
          workers->Assign(rank, -1);
          --active_workers;
        } else {
          std::this_thread::sleep_for(kPollPeriod);
        }
      }
    }
    throw;
  }
  stats.failed = progress.failed();
  stats.wall_s = SteadySeconds() - start_s;
  return stats;
}

void SweepRunner::Work(CoordinatorLink* coordinator) {
  std::optional<CaseOutcome> finished;
  while (true) {
    const int index = coordinator->Next(finished);
    if (index < 0) return;
    if (index >= static_cast<int>(cases_.size())) throw SweepError("the coordinator sent an unknown case");
    finished = RunBlocking(cases_[static_cast<std::size_t>(index)]);
    if (StopRequested()) return;
  }
}

}  // namespace spinner::study::sweep
