#pragma once

/// @file
/// CaseProcess: one sweep case as a child process -- the study executable with the case's
/// arguments, its stdout and stderr in files of the case's folder.
///
///   CaseProcess p = CaseProcess::Start(exe, args, dir / "stdout.txt", dir / "stderr.txt");
///   while (!p.Poll()) { ... }        // or p.Wait()
///   p.exit_status(), p.signal(), p.wall_s()
///
/// The child runs in a process group of its own (so Kill() reaches whatever it starts) and is
/// sent SIGTERM if the process that started it dies (Linux's parent-death signal), so a killed
/// sweep leaves no case running. If the executable cannot be started (not found, not
/// executable), Start() throws SweepError naming it and the reason: the child reports exec's
/// failure through a close-on-exec pipe, so Start() knows before it returns.

#include <filesystem>
#include <string>
#include <vector>

#include <sys/types.h>

namespace spinner::study::sweep {

class CaseProcess {
 public:
  /// @throws SweepError if the output files cannot be opened or the executable not run.
  static CaseProcess Start(const std::string& executable, const std::vector<std::string>& args,
                           const std::filesystem::path& stdout_file, const std::filesystem::path& stderr_file);

  CaseProcess(CaseProcess&& other) noexcept;
  CaseProcess& operator=(CaseProcess&& other) noexcept;
  CaseProcess(const CaseProcess&) = delete;
  CaseProcess& operator=(const CaseProcess&) = delete;
  /// Kills and reaps a child still running.
  ~CaseProcess();

  /// True once the child has exited (reaps it; never blocks).
  bool Poll();
  /// Blocks until the child exits.
  void Wait();
  /// SIGTERM to the child's group, then SIGKILL after `grace_s`; reaps it.
  void Kill(double grace_s = 2.0);

  bool running() const { return pid_ > 0 && !done_; }
  pid_t pid() const { return pid_; }
  /// Exit status (0..255), or -1 if a signal ended the child.
  int exit_status() const { return exit_status_; }
  /// The signal that ended the child, or 0.
  int signal() const { return signal_; }
  /// Wall time from the start to the exit (or until now while it runs).
  double wall_s() const;

 private:
  CaseProcess() = default;
  void Record(int status);

  pid_t pid_ = -1;
  bool done_ = false;
  int exit_status_ = -1, signal_ = 0;
  double start_s_ = 0, end_s_ = 0;
};

/// Seconds on the steady clock (for wall times).
double SteadySeconds();

}  // namespace spinner::study::sweep
