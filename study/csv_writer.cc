#include "spinner/study/csv_writer.h"

#include <charconv>
#include <cmath>
#include <stdexcept>

namespace spinner::study {

CsvWriter::CsvWriter(const std::filesystem::path& file, const std::vector<std::string>& columns)
    : path_(file), columns_(columns.size()) {
  if (columns.empty()) throw std::invalid_argument("CsvWriter '" + file.string() + "': no columns");
  std::string header;
  for (std::size_t i = 0; i < columns.size(); ++i) {
    const std::string& name = columns[i];
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos) {
      throw std::invalid_argument("CsvWriter '" + file.string() + "': bad column name '" + name +
                                  "' (empty, or holds a comma, quote or newline)");
    }
    header += (i == 0 ? "" : ",") + name;
  }
  file_ = std::fopen(file.c_str(), "wb");
  if (file_ == nullptr) throw std::runtime_error("cannot open '" + file.string() + "' for writing");
  header += '\n';
  std::fputs(header.c_str(), file_);
}

CsvWriter::~CsvWriter() {
  if (file_ != nullptr) std::fclose(file_);
}

void CsvWriter::AddRow(const double* values, std::size_t count) {
  if (file_ == nullptr) throw std::logic_error("CsvWriter '" + path_.string() + "': closed");
  if (count != columns_) {
    throw std::invalid_argument("CsvWriter '" + path_.string() + "': row " +
                                std::to_string(rows_) + " has " + std::to_string(count) +
                                " values, the header has " + std::to_string(columns_));
  }
  line_.clear();
  char buffer[32];
  for (std::size_t i = 0; i < count; ++i) {
    if (i > 0) line_ += ',';
    const double v = values[i];
    if (std::isnan(v)) {
      line_ += "nan";
    } else if (std::isinf(v)) {
      line_ += v > 0 ? "inf" : "-inf";
    } else {
      const auto result = std::to_chars(buffer, buffer + sizeof(buffer), v);
      line_.append(buffer, result.ptr);
    }
  }
  line_ += '\n';
  std::fwrite(line_.data(), 1, line_.size(), file_);
  ++rows_;
}

void CsvWriter::AddTextRow(const std::vector<std::string>& cells) {
  if (file_ == nullptr) throw std::logic_error("CsvWriter '" + path_.string() + "': closed");
  if (cells.size() != columns_) {
    throw std::invalid_argument("CsvWriter '" + path_.string() + "': row " + std::to_string(rows_) + " has " +
                                std::to_string(cells.size()) + " values, the header has " + std::to_string(columns_));
  }
  line_.clear();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    if (i > 0) line_ += ',';
    const std::string& c = cells[i];
    if (c.find_first_of(",\"\r\n") == std::string::npos) {
      line_ += c;
      continue;
    }
    line_ += '"';
    for (char ch : c) {
      if (ch == '"') line_ += '"';
      line_ += ch;
    }
    line_ += '"';
  }
  line_ += '\n';
  std::fwrite(line_.data(), 1, line_.size(), file_);
  ++rows_;
}

void CsvWriter::Close() {
  if (file_ == nullptr) return;
  const bool failed = std::ferror(file_) != 0;
  const bool close_failed = std::fclose(file_) != 0;
  file_ = nullptr;
  if (failed || close_failed) throw std::runtime_error("error writing '" + path_.string() + "'");
}

}  // namespace spinner::study
