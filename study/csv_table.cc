#include "spinner/study/csv_table.h"

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <utility>

#include "spinner/study/csv_writer.h"

namespace spinner::study {

void CsvTable::AddColumn(std::string name, std::vector<double> values, bool constant) {
  if (std::find(names_.begin(), names_.end(), name) != names_.end()) {
    throw std::invalid_argument("CsvTable: column '" + name + "' is added twice");
  }
  names_.push_back(std::move(name));
  columns_.push_back(std::move(values));
  constant_.push_back(constant);
}

void CsvTable::Add(std::string name, std::vector<double> values) {
  AddColumn(std::move(name), std::move(values), false);
}

void CsvTable::AddConstant(std::string name, double value) {
  AddColumn(std::move(name), {value}, true);
}

std::size_t CsvTable::rows() const {
  std::size_t rows = 0;
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    if (!constant_[i]) rows = std::max(rows, columns_[i].size());
  }
  return rows;
}

void CsvTable::Write(const std::filesystem::path& file) const {
  CsvWriter csv(file, names_);
  const std::size_t n = rows();
  std::vector<double> row(columns_.size());
  for (std::size_t k = 0; k < n; ++k) {
    for (std::size_t i = 0; i < columns_.size(); ++i) {
      const std::vector<double>& c = columns_[i];
      row[i] = constant_[i] ? c[0] : k < c.size() ? c[k] : std::numeric_limits<double>::quiet_NaN();
    }
    csv.AddRow(row);
  }
  csv.Close();
}

}  // namespace spinner::study
