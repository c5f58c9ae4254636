#pragma once

/// @file
/// The sweep's links between MPI ranks (Open MPI, as `mpirun -np N spinner-sweep ...` or
/// `srun` starts it): rank 0 coordinates, every other rank is a worker. A worker sends a
/// request (tag kRequest) carrying the outcome of the case it just finished (CaseOutcome's
/// JSON; empty on its first request) and receives the next case's index (tag kAssign; -1:
/// stop). Messages are small (one index, one outcome); MPI is initialized only when a launcher
/// started the process (LaunchedByMpi()), so a plain `spinner-sweep` never touches MPI.

#include <optional>

#include "spinner/study/sweep/sweep_runner.h"

namespace spinner::tools {

/// True if mpirun, mpiexec or srun (PMI/PMIx) started this process.
bool LaunchedByMpi();

/// MPI_Init / MPI_Finalize for the process's lifetime, with this rank and the world's size.
class MpiSession {
 public:
  MpiSession(int* argc, char*** argv);
  ~MpiSession();
  MpiSession(const MpiSession&) = delete;
  MpiSession& operator=(const MpiSession&) = delete;
  int rank() const { return rank_; }
  int size() const { return size_; }
  /// Ends every rank of the job (after an error on one of them).
  [[noreturn]] void Abort(int status);

 private:
  int rank_ = 0, size_ = 1;
};

class MpiWorkerLink final : public study::sweep::WorkerLink {
 public:
  explicit MpiWorkerLink(int world_size) : workers_(world_size - 1) {}
  int num_workers() const override { return workers_; }
  bool Poll(int* rank, std::optional<study::sweep::CaseOutcome>* finished) override;
  void Assign(int rank, int index) override;

 private:
  int workers_;
};

class MpiCoordinatorLink final : public study::sweep::CoordinatorLink {
 public:
  int Next(const std::optional<study::sweep::CaseOutcome>& finished) override;
};

}  // namespace spinner::tools
