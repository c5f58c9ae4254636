#pragma once
/// @file
/// For the sweep's tests: a sweep file over sweep_fake_study (its path is SWEEP_FAKE_STUDY),
/// and the fake's log, one line per start and end of a case.

#include <filesystem>
#include <fstream>
#include <map>
#include <string>

namespace spinner::testing {

/// `study:` the fake, then `body` (the rest of a sweep file).
inline std::string FakeSweep(const std::string& body) {
  return std::string("study: ") + SWEEP_FAKE_STUDY + "\n" + body;
}

/// How often each case folder appears in the fake's log with `what` ("start" or "end").
inline std::map<std::string, int> CountLog(const std::filesystem::path& log, const std::string& what) {
  std::map<std::string, int> count;
  std::ifstream in(log);
  std::string word, dir;
  while (in >> word >> dir) {
    if (word == what) ++count[std::filesystem::path(dir).filename().string()];
  }
  return count;
}

}  // namespace spinner::testing
