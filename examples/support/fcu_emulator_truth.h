#pragma once
/// @file
/// What spinner-fcu-emulator knows and the flyer does not: the vehicle's true state, sampled
/// at a fixed rate, the hover metrics computed from it, and the emulator's own lateness
/// against the wall clock.
///
/// Hover metrics over an interval [t0, t1] of the samples, against the start position p0:
///   e(t) = |p(t) - p0| (3-D);  rms = sqrt(mean e^2);  max = max e;
///   the same over the last `window_s` of the interval (all of it if it is shorter);
///   mean yaw rate = mean w_B.z; min altitude = min z_W (the ground is z_W = 0);
///   tilt = angle between z_B and z_W; crashed = min altitude < 0.1 m or max tilt > 60 deg.
/// Roll and pitch are the ZYX Euler angles of q_WB (as spinner-gust reports them).

#include <cstdint>
#include <filesystem>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/viewer/replay_manifest.h"
#include "spinner/viewer/replay_recorder.h"

namespace spinner::examples {

struct TruthSample {
  double t = 0.0;
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotor_rpm = Eigen::Vector3d::Zero();
  Eigen::Vector3d rpm_cmd = Eigen::Vector3d::Zero();
  bool failsafe = false;
};

struct HoverMetrics {
  double interval_s[2] = {0.0, 0.0};
  int samples = 0;
  double rms_error_m = 0.0, max_error_m = 0.0;
  double window_s = 0.0;  ///< the last-window interval's length
  double window_rms_error_m = 0.0, window_max_error_m = 0.0;
  double mean_yaw_rate_rad_s = 0.0;
  double min_altitude_m = 0.0, max_tilt_deg = 0.0;
  bool crashed = false;
  Eigen::Vector3d final_position_m = Eigen::Vector3d::Zero();
};

class TruthLog {
 public:
  void Add(const TruthSample& sample) { samples_.push_back(sample); }
  const std::vector<TruthSample>& samples() const { return samples_; }

  /// The file comment's metrics over the samples with t in [t0, t1] (all zeros and crashed
  /// false if there are none).
  HoverMetrics Evaluate(const Eigen::Vector3d& p0, double t0, double t1, double window_s = 10.0) const;

  /// t, x_m, y_m, z_m, roll_rad, pitch_rad, tilt_rad, yaw_rate_rad_s, error_m, rpm0..2,
  /// rpm_cmd0..2, failsafe. @throws std::runtime_error naming the file.
  void WriteCsv(const std::filesystem::path& file, const Eigen::Vector3d& p0) const;

 private:
  std::vector<TruthSample> samples_;
};

/// A truth sample as the replay's pose record (truth only; the rotor speeds in rad/s).
viewer::PoseRecord TruthPoseRecord(const TruthSample& sample);

/// The emulator's replay (docs/replay.md) at `dir`: the poses layer alone, from the truth log
/// after the run (no file I/O while it flies) -- the true pose, velocity, body rates and rotor
/// speeds, no estimate or reference (NaN); at params.pose_rate_hz or the log's rate
/// (csv_rate_hz), whichever is lower. Nothing if !params.enabled. @throws std::runtime_error
/// as viewer::ReplayWriter.
void WriteTruthReplay(const std::filesystem::path& dir, const viewer::ReplayParams& params,
                      const viewer::VehicleGeometry& vehicle, const TruthLog& log);

/// Lateness samples (ms, >= 0) in a fixed histogram of 10 us bins up to 1 s (beyond: the last
/// bin), with the exact maximum and mean: no allocation per sample, any run length.
class LagHistogram {
 public:
  LagHistogram();
  void Add(double ms);
  std::uint64_t count() const { return count_; }
  double max_ms() const { return max_; }
  double mean_ms() const { return count_ > 0 ? sum_ / static_cast<double>(count_) : 0.0; }
  /// The upper edge of the bin holding the q-quantile (q in [0, 1]); 0 without samples.
  double Percentile(double q) const;

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  double max_ = 0.0, sum_ = 0.0;
};

}  // namespace spinner::examples
