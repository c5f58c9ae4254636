#pragma once
/// @file
/// Runs a study executable as a user would, for the example tests. The test target defines
/// SPINNER_BIN_DIR (the build's bin/ directory).

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <sys/wait.h>

namespace spinner::testing {

/// Runs `SPINNER_BIN_DIR/<name> --quiet <args>` with stdout and stderr into `log`; returns its
/// exit status (-1 if it did not exit normally).
inline int RunStudyBinary(const std::string& name, const std::string& args,
                          const std::filesystem::path& log) {
  const std::string cmd = (std::filesystem::path(SPINNER_BIN_DIR) / name).string() + " --quiet " +
                          args + " >" + log.string() + " 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The whole file ("" if it cannot be read).
inline std::string ReadFile(const std::filesystem::path& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace spinner::testing
