#include "spinner/study/sweep/case_process.h"

#include <cerrno>
#include <chrono>
#include <cstring>
#include <thread>

#include <fcntl.h>
#include <signal.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>

#include "spinner/study/sweep/sweep_spec.h"

namespace spinner::study::sweep {

double SteadySeconds() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

CaseProcess CaseProcess::Start(const std::string& executable, const std::vector<std::string>& args,
                               const std::filesystem::path& stdout_file, const std::filesystem::path& stderr_file) {
  const int out = ::open(stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  const int err = out < 0 ? -1 : ::open(stderr_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (out < 0 || err < 0) {
    const std::string why = std::strerror(errno);
    if (out >= 0) ::close(out);
    throw SweepError("cannot write " + (out < 0 ? stdout_file : stderr_file).string() + ": " + why);
  }
  int report[2];  // exec's errno, if exec fails; closed by a successful exec
  if (::pipe2(report, O_CLOEXEC) != 0) {
    ::close(out);
    ::close(err);
    throw SweepError(std::string("cannot create a pipe: ") + std::strerror(errno));
  }
  // Everything the child needs, built before fork (no allocation after it).
  std::vector<char*> argv;
  argv.push_back(const_cast<char*>(executable.c_str()));
  for (const std::string& a : args) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  const pid_t parent = ::getpid();

  CaseProcess p;
  p.start_s_ = SteadySeconds();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const std::string why = std::strerror(errno);
    ::close(out);
    ::close(err);
    ::close(report[0]);
    ::close(report[1]);
    throw SweepError("cannot fork: " + why);
  }
  if (pid == 0) {  // the child: async-signal-safe calls only
    ::setpgid(0, 0);
    ::prctl(PR_SET_PDEATHSIG, SIGTERM);
    if (::getppid() != parent) ::_exit(127);  // the parent died before prctl
    ::signal(SIGINT, SIG_DFL);
    ::signal(SIGTERM, SIG_DFL);
    ::signal(SIGPIPE, SIG_DFL);
    const int null = ::open("/dev/null", O_RDONLY);
    if (null >= 0) ::dup2(null, STDIN_FILENO);
    ::dup2(out, STDOUT_FILENO);
    ::dup2(err, STDERR_FILENO);
    ::execv(executable.c_str(), argv.data());
    const int e = errno;
    ssize_t ignored = ::write(report[1], &e, sizeof(e));
    (void)ignored;
    ::_exit(127);
  }
  ::close(out);
  ::close(err);
  ::close(report[1]);
  p.pid_ = pid;
  int child_errno = 0;
  ssize_t n;
  do {
    n = ::read(report[0], &child_errno, sizeof(child_errno));
  } while (n < 0 && errno == EINTR);
  ::close(report[0]);
  if (n == static_cast<ssize_t>(sizeof(child_errno))) {
    p.Wait();
    throw SweepError("cannot run " + executable + ": " + std::strerror(child_errno));
  }
  return p;
}

CaseProcess::CaseProcess(CaseProcess&& other) noexcept { *this = std::move(other); }

CaseProcess& CaseProcess::operator=(CaseProcess&& other) noexcept {
  if (this != &other) {
    if (running()) Kill(0.5);
    pid_ = other.pid_;
    done_ = other.done_;
    exit_status_ = other.exit_status_;
    signal_ = other.signal_;
    start_s_ = other.start_s_;
    end_s_ = other.end_s_;
    other.pid_ = -1;
  }
  return *this;
}

CaseProcess::~CaseProcess() {
  if (running()) Kill(0.5);
}

void CaseProcess::Record(int status) {
  done_ = true;
  end_s_ = SteadySeconds();
  if (WIFEXITED(status)) {
    exit_status_ = WEXITSTATUS(status);
  } else if (WIFSIGNALED(status)) {
    signal_ = WTERMSIG(status);
  }
}

bool CaseProcess::Poll() {
  if (!running()) return true;
  int status = 0;
  const pid_t r = ::waitpid(pid_, &status, WNOHANG);
  if (r == pid_) Record(status);
  return done_;
}

void CaseProcess::Wait() {
  while (running()) {
    int status = 0;
    const pid_t r = ::waitpid(pid_, &status, 0);
    if (r == pid_) Record(status);
    if (r < 0 && errno != EINTR) break;
  }
}

void CaseProcess::Kill(double grace_s) {
  if (!running()) return;
  ::kill(-pid_, SIGTERM);
  const double deadline = SteadySeconds() + grace_s;
  while (!Poll() && SteadySeconds() < deadline) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  if (running()) {
    ::kill(-pid_, SIGKILL);
    Wait();
  }
}

double CaseProcess::wall_s() const { return (done_ ? end_s_ : SteadySeconds()) - start_s_; }

}  // namespace spinner::study::sweep
