#include "spinner/systems/primitives/vector_log.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "spinner/systems/primitives/argument_check.h"

namespace spinner::systems {

Eigen::Map<const Eigen::VectorXd> VectorLogRecord::value(int k) const {
  if (k < 0 || k >= num_samples()) {
    throw std::out_of_range("VectorLogRecord::value(" + std::to_string(k) + "): the log has " +
                            std::to_string(num_samples()) + " samples");
  }
  return Eigen::Map<const Eigen::VectorXd>(values_.data() + static_cast<size_t>(k) * size_, size_);
}

void VectorLogRecord::Append(double t, const Eigen::Ref<const Eigen::VectorXd>& u) {
  if (u.size() != size_) {
    throw std::invalid_argument("VectorLogRecord::Append: the log has size " +
                                std::to_string(size_) + ", got a vector of size " +
                                std::to_string(u.size()));
  }
  times_.push_back(t);
  values_.insert(values_.end(), u.data(), u.data() + u.size());
}

void VectorLogRecord::Reserve(int num_samples) {
  times_.reserve(static_cast<size_t>(num_samples));
  values_.reserve(static_cast<size_t>(num_samples) * static_cast<size_t>(size_));
}

VectorLog::VectorLog(int size, const VectorLogOptions& options) : size_(size), options_(options) {
  internal::ThrowUnlessPositiveSize("VectorLog", "the input size", size);
  if (!(std::isfinite(options.period) && options.period >= 0.0)) {
    throw std::invalid_argument(
        "VectorLog: the period must be >= 0 and finite (0 logs every step), got " +
        internal::FormatDouble(options.period) + " s");
  }
  if (!(std::isfinite(options.offset) && options.offset >= 0.0)) {
    throw std::invalid_argument("VectorLog: the offset must be >= 0 and finite, got " +
                                internal::FormatDouble(options.offset) + " s");
  }
  if (options.reserve < 0) {
    throw std::invalid_argument("VectorLog: reserve must be >= 0 samples, got " +
                                std::to_string(options.reserve));
  }
  DeclareVectorInputPort("u", size);
  scratch_index_ = DeclareScratch(VectorLogRecord(size));
  if (options.period > 0.0) {
    DeclarePeriodicPublishEvent(options.period, options.offset, &VectorLog::Record);
  } else {
    DeclarePerStepPublishEvent(&VectorLog::Record);
  }
  DeclareForcedPublishEvent(&VectorLog::Record);
}

void VectorLog::SetDefaultState(Context* context) const {
  // Not state: the record's capacity. A copied std::vector does not keep the
  // model's capacity, so each new context reserves its own.
  context->get_mutable_scratch<VectorLogRecord>(scratch_index_).Reserve(options_.reserve);
}

const VectorLogRecord& VectorLog::GetLog(const Context& context) const {
  return GetMutableLog(context);
}

VectorLogRecord& VectorLog::GetMutableLog(const Context& context) const {
  ValidateContext(context);
  return context.get_mutable_scratch<VectorLogRecord>(scratch_index_);
}

void VectorLog::Record(const Context& context) const {
  context.get_mutable_scratch<VectorLogRecord>(scratch_index_)
      .Append(context.get_time(), get_input_port(0).Eval(context));
}

void VectorLog::WriteCsv(const Context& context, const std::string& path,
                         const std::vector<std::string>& column_names) const {
  const VectorLogRecord& log = GetLog(context);
  const std::string where = "VectorLog::WriteCsv on system '" + GetPathName() + "'";
  if (static_cast<int>(column_names.size()) != size_) {
    std::string names;
    for (size_t i = 0; i < column_names.size(); ++i) names += (i ? ", " : "") + column_names[i];
    throw std::invalid_argument(where + ": " + std::to_string(column_names.size()) +
                                " column names (" + (names.empty() ? "none" : names) +
                                ") for a log of size " + std::to_string(size_));
  }
  for (size_t i = 0; i < column_names.size(); ++i) {
    const std::string& name = column_names[i];
    if (name.empty() || name.find_first_of(",\"\r\n") != std::string::npos) {
      throw std::invalid_argument(where + ": column name " + std::to_string(i) + " ('" + name +
                                  "') must be non-empty and hold no comma, quote or line break");
    }
  }
  std::FILE* file = std::fopen(path.c_str(), "w");
  if (file == nullptr) {
    throw std::runtime_error(where + ": cannot open '" + path +
                             "' for writing: " + std::strerror(errno));
  }
  std::fputs("t", file);
  for (const std::string& name : column_names) std::fprintf(file, ",%s", name.c_str());
  std::fputc('\n', file);
  for (int k = 0; k < log.num_samples(); ++k) {
    std::fprintf(file, "%.17g", log.times()[static_cast<size_t>(k)]);
    const auto u = log.value(k);
    for (int i = 0; i < size_; ++i) std::fprintf(file, ",%.17g", u[i]);
    std::fputc('\n', file);
  }
  const bool write_failed = std::ferror(file) != 0;
  if (std::fclose(file) != 0 || write_failed) {
    throw std::runtime_error(where + ": writing '" + path + "' failed");
  }
}

}  // namespace spinner::systems
