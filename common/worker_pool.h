#pragma once
/// @file
/// WorkerPool: a few long-lived threads for a block's data-parallel work (the
/// Lidar's chunks of a frame), so that a frame costs no thread creation.
///
/// Run(fn, arg) calls fn(arg, t) for t = 0 .. size() - 1 at once -- t = 0 on
/// the calling thread, the others on the workers -- and returns when all have
/// returned; an exception thrown by any of them is rethrown (the first one).
/// Runs are serialized (one at a time), so one pool may serve many contexts.
/// Run allocates nothing: `fn` is a plain function pointer and `arg` its data.

#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>
#include <vector>

namespace spinner {

class WorkerPool {
 public:
  /// num_threads >= 1 (1: no workers; Run calls fn(arg, 0) and returns).
  explicit WorkerPool(int num_threads);
  ~WorkerPool();
  WorkerPool(const WorkerPool&) = delete;
  WorkerPool& operator=(const WorkerPool&) = delete;

  int size() const { return static_cast<int>(workers_.size()) + 1; }
  void Run(void (*fn)(void*, int), void* arg);

 private:
  void Work(int index);

  std::mutex run_mutex_;
  std::mutex mutex_;
  std::condition_variable wake_, done_;
  void (*fn_)(void*, int) = nullptr;
  void* arg_ = nullptr;
  std::uint64_t generation_ = 0;
  int pending_ = 0;
  bool stop_ = false;
  std::exception_ptr error_;
  std::vector<std::thread> workers_;
};

}  // namespace spinner
