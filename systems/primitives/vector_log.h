#pragma once
/// @file
/// VectorLog: records its vector input with the time of each sample.
///
/// @verbatim
///             +-----------+
///   u [n] --->| VectorLog |   (no outputs; the record lives in the context)
///             +-----------+
/// @endverbatim
///
/// When it samples (VectorLogOptions::period):
/// - period == 0: after Simulator::Initialize and after every integration
///   step (a per-step publish), so the record starts with the initial value;
/// - period > 0: at t_k = offset + k * period (a periodic publish). Under
///   the Simulator's rule that AdvanceTo(t_f) leaves events at t_f pending,
///   period 0.01 over AdvanceTo(1.0) from t = 0 gives 100 samples at
///   0, 0.01, ..., 0.99 (times k * period, not running sums).
/// ForcedPublish(context) also records one sample, in both modes.
///
/// The record is per-context scratch (Context::get_mutable_scratch): the
/// system stays immutable, and two contexts keep two logs. With
/// `reserve = N`, each new context preallocates N samples, so a run of up to
/// N samples allocates nothing; beyond that the record grows as a std::vector.

#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

/// Samples of an n-vector signal: times[k] and value(k).
class VectorLogRecord {
 public:
  VectorLogRecord() = default;
  explicit VectorLogRecord(int size) : size_(size) {}

  int size() const { return size_; }
  int num_samples() const { return static_cast<int>(times_.size()); }
  const std::vector<double>& times() const { return times_; }
  double time(int k) const { return times_.at(static_cast<size_t>(k)); }
  /// Sample k (a view; valid until the next Append or Clear).
  Eigen::Map<const Eigen::VectorXd> value(int k) const;
  /// All samples as a size() x num_samples() matrix (a view).
  Eigen::Map<const Eigen::MatrixXd> data() const {
    return Eigen::Map<const Eigen::MatrixXd>(values_.data(), size_, num_samples());
  }

  /// Appends one sample (allocates only beyond the reserved capacity).
  void Append(double t, const Eigen::Ref<const Eigen::VectorXd>& u);
  /// Preallocates room for `num_samples` samples in total.
  void Reserve(int num_samples);
  /// Forgets the samples, keeping the capacity.
  void Clear() {
    times_.clear();
    values_.clear();
  }
  int capacity() const { return static_cast<int>(times_.capacity()); }

 private:
  int size_ = 0;
  std::vector<double> times_;
  std::vector<double> values_;  // column-major: sample k at [k * size_, (k + 1) * size_)
};

struct VectorLogOptions {
  double period = 0.0;  ///< 0: every step (and Initialize); > 0: at offset + k * period [s]
  double offset = 0.0;  ///< first sample time when period > 0 [s]
  int reserve = 0;      ///< samples preallocated in each new context
};

class VectorLog final : public LeafSystem {
 public:
  /// Throws std::invalid_argument if size < 1, period < 0 or not finite,
  /// offset < 0 or not finite, or reserve < 0.
  explicit VectorLog(int size, const VectorLogOptions& options = VectorLogOptions());

  int size() const { return size_; }
  const VectorLogOptions& options() const { return options_; }

  /// The record in `context` (this block's own context; from a diagram's
  /// context use Diagram::GetSubsystemContext).
  const VectorLogRecord& GetLog(const Context& context) const;
  /// The record, to Clear() it between runs (scratch is mutable through a const context).
  VectorLogRecord& GetMutableLog(const Context& context) const;

  /// Writes the record as CSV: a header `t,<names...>`, then one line per
  /// sample with every number printed to 17 significant digits (round-trips
  /// exactly). Throws std::invalid_argument if the number of names differs
  /// from size() or a name is empty or holds a comma, quote or line break;
  /// std::runtime_error if the file cannot be written.
  void WriteCsv(const Context& context, const std::string& path,
                const std::vector<std::string>& column_names) const;

 private:
  void SetDefaultState(Context* context) const override;
  void Record(const Context& context) const;
  int size_;
  VectorLogOptions options_;
  int scratch_index_ = -1;
};

}  // namespace spinner::systems
