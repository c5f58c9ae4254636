#pragma once

/// @file
/// CsvWriter: a time series as CSV, the form tools/plot_study.py reads.
///
///   CsvWriter csv(options.out_dir() / "position.csv", {"t", "x_m", "y_m", "z_m"});
///   csv.AddRow({t, p.x(), p.y(), p.z()});
///
/// The first row is the header; by convention the first column is time `t` in seconds, and
/// column names carry their units (`yaw_rate_rad_s`). Numbers are written in the shortest form
/// that reads back to the same double; NaN is written as `nan` and infinities as `inf`/`-inf`
/// (a CSV may hold "no value yet"; results.json may not). Rows go through a buffered stream;
/// Close() (or the destructor) flushes and closes the file.
///
/// Throws std::invalid_argument for an empty header or a column name with a comma, quote or
/// newline, or a row whose size differs from the header's; std::runtime_error naming the file if
/// it cannot be opened or written.

#include <cstddef>
#include <cstdio>
#include <filesystem>
#include <initializer_list>
#include <string>
#include <vector>

namespace spinner::study {

class CsvWriter {
 public:
  CsvWriter(const std::filesystem::path& file, const std::vector<std::string>& columns);
  ~CsvWriter();

  CsvWriter(const CsvWriter&) = delete;
  CsvWriter& operator=(const CsvWriter&) = delete;

  void AddRow(std::initializer_list<double> row) { AddRow(row.begin(), row.size()); }
  void AddRow(const std::vector<double>& row) { AddRow(row.data(), row.size()); }
  void AddRow(const double* values, std::size_t count);
  /// A row of text cells (a table that mixes names and numbers, e.g. a sweep's): a cell with
  /// a comma, quote or line break is quoted as RFC 4180 says (quotes doubled).
  void AddTextRow(const std::vector<std::string>& cells);

  /// Flushes and closes; further rows throw. @throws std::runtime_error on a write error.
  void Close();

  std::size_t columns() const { return columns_; }
  std::size_t rows() const { return rows_; }
  const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
  std::FILE* file_ = nullptr;
  std::size_t columns_ = 0;
  std::size_t rows_ = 0;
  std::string line_;  // reused: no allocation per row once warmed up
};

}  // namespace spinner::study
