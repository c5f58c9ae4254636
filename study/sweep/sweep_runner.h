#pragma once

/// @file
/// SweepRunner: runs a sweep's unfinished cases, each as its own process, on this process's
/// slots and on remote workers (MPI ranks), and records each outcome in its case's folder.
///
/// Layout of the output folder:
/// @code
///   OUT/sweep.yaml            the sweep file, as run
///   OUT/cases/<id>/           the case's --out: its results.json, CSV, ... and
///                 stdout.txt, stderr.txt, case.json (CaseOutcome: written once it finished)
/// @endcode
///
/// One process coordinates (rank 0, or the only process): it holds the queue of unfinished
/// cases, runs up to `jobs` of them at once itself, hands the next case to whichever worker
/// asks (dynamic distribution: cases differ in cost), and writes every case.json. A worker
/// (Work()) asks for a case, runs it, and asks again with the outcome, until told to stop.
///
/// Resuming: a case whose folder has a case.json with the same arguments is finished and is
/// skipped; with other arguments the folder holds another sweep, and Coordinate() throws
/// SweepError naming the case (nothing is overwritten). A case interrupted (the sweep killed,
/// SIGINT or SIGTERM) has no case.json and runs again next time.
///
/// A case that exits with status 2 -- the studies' configuration or usage error -- stops the
/// sweep: every case shares the file's keys, so the others would fail the same way. Its stderr
/// is in the message; nothing is recorded for it.

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "spinner/study/sweep/case_outcome.h"
#include "spinner/study/sweep/case_process.h"
#include "spinner/study/sweep/sweep_spec.h"

namespace spinner::study::sweep {

/// Rank 0's view of the other processes of an MPI job.
class WorkerLink {
 public:
  virtual ~WorkerLink() = default;
  virtual int num_workers() const = 0;
  /// A worker's request, if one has arrived (never blocks): its rank, and the outcome of the
  /// case it finished, if any.
  virtual bool Poll(int* rank, std::optional<CaseOutcome>* finished) = 0;
  /// Gives `rank` case `index` to run, or tells it to stop (index -1).
  virtual void Assign(int rank, int index) = 0;
};

/// A worker's view of rank 0.
class CoordinatorLink {
 public:
  virtual ~CoordinatorLink() = default;
  /// Reports `finished` (if any) and blocks for the next case's index; -1: stop.
  virtual int Next(const std::optional<CaseOutcome>& finished) = 0;
};

struct SweepRunOptions {
  std::filesystem::path out_dir;
  std::string executable;   ///< absolute path of the study
  int jobs = 1;             ///< cases at once in this process
  bool progress = true;     ///< progress on stderr
  int rank = 0;
};

struct SweepRunStats {
  int total = 0, skipped = 0, ran = 0, failed = 0;
  double wall_s = 0;
  bool interrupted = false;
};

class SweepRunner {
 public:
  SweepRunner(SweepSpec spec, SweepRunOptions options);

  /// Coordinates the whole sweep (see the file comment); `workers` may be null.
  /// @throws SweepError (another sweep's folder, a configuration error, a case that cannot start)
  SweepRunStats Coordinate(WorkerLink* workers);
  /// Runs the cases the coordinator hands out until it says stop.
  void Work(CoordinatorLink* coordinator);

  const std::vector<SweepCase>& cases() const { return cases_; }
  std::filesystem::path CaseDir(const SweepCase& c) const;

 private:
  /// Starts case `c` in its folder; `args` receives its arguments.
  CaseProcess Launch(const SweepCase& c, std::vector<std::string>* args) const;
  CaseOutcome RunBlocking(const SweepCase& c);

  SweepSpec spec_;
  SweepRunOptions options_;
  std::vector<SweepCase> cases_;
};

/// Asks the runner's loops to stop (from a signal handler: sets a flag).
void RequestStop();
bool StopRequested();

/// The outcome of a finished process: status, wall time, stderr tail, whether results.json exists.
CaseOutcome MakeOutcome(const SweepCase& c, const std::vector<std::string>& args, int exit_status, int signal,
                        double wall_s, const std::filesystem::path& dir, int rank);

}  // namespace spinner::study::sweep
