#pragma once

/// @file
/// CsvTable: named columns of numbers, written as one CSV (csv_writer.h) when they are all in.
///
///   CsvTable table;
///   table.Add("t", flight.t);
///   table.Add("trial1_x_m", flight.true_x);
///   table.AddConstant("threshold_m", 0.05);
///   table.Write(options.out_dir() / "track.csv");
///
/// Columns may differ in length: the table has as many rows as its longest column, and a
/// shorter one is padded with NaN (an empty cell to tools/plot_study.py, which skips it), so
/// flights of different lengths, or a point cloud beside a path, can share one file. A constant
/// column repeats its value on every row. Columns keep the order in which they were added.
///
/// Throws std::invalid_argument for a name given twice or one CsvWriter rejects;
/// std::runtime_error naming the file if it cannot be written.

#include <cstddef>
#include <filesystem>
#include <string>
#include <vector>

namespace spinner::study {

class CsvTable {
 public:
  void Add(std::string name, std::vector<double> values);
  void AddConstant(std::string name, double value);

  std::size_t rows() const;
  const std::vector<std::string>& names() const { return names_; }

  void Write(const std::filesystem::path& file) const;

 private:
  void AddColumn(std::string name, std::vector<double> values, bool constant);

  std::vector<std::string> names_;
  std::vector<std::vector<double>> columns_;
  std::vector<bool> constant_;
};

}  // namespace spinner::study
