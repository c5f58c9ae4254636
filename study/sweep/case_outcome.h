#pragma once

/// @file
/// CaseOutcome: what became of one sweep case, as recorded in `cases/<id>/case.json` --
/// the record that makes a sweep resumable (a case with one is finished and is not run again).
///
///   {"index": 7, "id": "0007", "args": ["--quiet", "--out", ...], "exit_status": 0,
///    "signal": 0, "ok": true, "results": true, "wall_s": 12.3, "host": "node1", "rank": 1,
///    "stderr_tail": "..."}
///
/// `ok` is a clean exit with a results.json. A crash (a signal), a non-zero exit or a missing
/// results.json is a finished, failed case: its exit status, signal and the last lines of its
/// stderr are kept. Outcomes travel between MPI ranks as this JSON text.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace spinner::study::sweep {

struct CaseOutcome {
  int index = -1;
  std::string id;
  std::vector<std::string> args;  ///< the study's arguments (without the executable)
  int exit_status = -1;           ///< -1 if a signal ended it
  int signal = 0;
  bool results = false;           ///< results.json was written
  double wall_s = 0;
  std::string host;
  int rank = 0;
  std::string stderr_tail;

  bool ok() const { return exit_status == 0 && signal == 0 && results; }
  /// `ok`, `exit 3`, `signal 11 (Segmentation fault)`, `no results.json`.
  std::string Status() const;

  std::string ToJson() const;
  /// @throws SweepError naming `source` if the text is not an outcome.
  static CaseOutcome FromJson(const std::string& text, const std::string& source);
};

/// Writes `dir/case.json` atomically (a temporary file renamed over it).
void WriteCaseRecord(const std::filesystem::path& dir, const CaseOutcome& outcome);
/// Reads `dir/case.json` if it exists. @throws SweepError if it exists but is not readable.
std::optional<CaseOutcome> ReadCaseRecord(const std::filesystem::path& dir);

/// The last `max_lines` lines (at most `max_bytes`) of a text file; "" if it cannot be read.
std::string TailOfFile(const std::filesystem::path& file, int max_lines = 20, std::size_t max_bytes = 4000);

/// The number at a dotted JSON path (`rms_error_m.0`, `nmpc_solve_ms.p99`) of the JSON file
/// `file`: a number, or a bool as 0/1. nullopt if the file, the path or a number is missing
/// (null included). @throws SweepError if the file exists but is not JSON.
std::optional<double> ReadJsonNumber(const std::filesystem::path& file, const std::string& path);
/// The same for several paths, reading the file once.
std::vector<std::optional<double>> ReadJsonNumbers(const std::filesystem::path& file,
                                                   const std::vector<std::string>& paths);

/// The host's name (for the record of where a case ran).
std::string HostName();

}  // namespace spinner::study::sweep
