#include "examples/support/fcu_emulator_truth.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "spinner/study/csv_writer.h"
#include "spinner/viewer/replay_writer.h"

namespace spinner::examples {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBinMs = 0.01;
constexpr int kBins = 100000;  // 1 s

struct Angles {
  double roll, pitch, tilt;
};

Angles AnglesOf(const Eigen::Quaterniond& q) {
  const Eigen::Matrix3d R = q.normalized().toRotationMatrix();
  return {std::atan2(R(2, 1), R(2, 2)), std::asin(std::clamp(-R(2, 0), -1.0, 1.0)),
          std::acos(std::clamp(R(2, 2), -1.0, 1.0))};
}

}  // namespace

HoverMetrics TruthLog::Evaluate(const Eigen::Vector3d& p0, double t0, double t1, double window_s) const {
  HoverMetrics m;
  m.interval_s[0] = t0;
  m.interval_s[1] = t1;
  const double w0 = std::max(t0, t1 - window_s);
  m.window_s = t1 - w0;
  double sum2 = 0.0, wsum2 = 0.0, yaw = 0.0;
  int wcount = 0;
  m.min_altitude_m = std::numeric_limits<double>::infinity();
  for (const TruthSample& s : samples_) {
    if (s.t < t0 - 1e-9 || s.t > t1 + 1e-9) continue;
    const double e = (s.p_W - p0).norm();
    sum2 += e * e;
    m.max_error_m = std::max(m.max_error_m, e);
    if (s.t >= w0 - 1e-9) {
      wsum2 += e * e;
      m.window_max_error_m = std::max(m.window_max_error_m, e);
      ++wcount;
    }
    yaw += s.w_B.z();
    m.min_altitude_m = std::min(m.min_altitude_m, s.p_W.z());
    m.max_tilt_deg = std::max(m.max_tilt_deg, AnglesOf(s.q_WB).tilt * 180.0 / kPi);
    m.final_position_m = s.p_W;
    ++m.samples;
  }
  if (m.samples == 0) {
    m.min_altitude_m = 0.0;
    return m;
  }
  m.rms_error_m = std::sqrt(sum2 / m.samples);
  m.window_rms_error_m = wcount > 0 ? std::sqrt(wsum2 / wcount) : 0.0;
  m.mean_yaw_rate_rad_s = yaw / m.samples;
  m.crashed = m.min_altitude_m < 0.1 || m.max_tilt_deg > 60.0;
  return m;
}

void TruthLog::WriteCsv(const std::filesystem::path& file, const Eigen::Vector3d& p0) const {
  study::CsvWriter csv(file, {"t", "x_m", "y_m", "z_m", "roll_rad", "pitch_rad", "tilt_rad", "yaw_rate_rad_s", "error_m",
                       "rpm0", "rpm1", "rpm2", "rpm_cmd0", "rpm_cmd1", "rpm_cmd2", "failsafe"});
  for (const TruthSample& s : samples_) {
    const Angles a = AnglesOf(s.q_WB);
    csv.AddRow({s.t, s.p_W.x(), s.p_W.y(), s.p_W.z(), a.roll, a.pitch, a.tilt, s.w_B.z(), (s.p_W - p0).norm(),
                s.rotor_rpm[0], s.rotor_rpm[1], s.rotor_rpm[2], s.rpm_cmd[0], s.rpm_cmd[1], s.rpm_cmd[2],
                s.failsafe ? 1.0 : 0.0});
  }
  csv.Close();
}

LagHistogram::LagHistogram() : bins_(kBins, 0) {}

void LagHistogram::Add(double ms) {
  const double v = std::isfinite(ms) ? std::max(0.0, ms) : 1e3;
  const int bin = std::min(kBins - 1, static_cast<int>(v / kBinMs));
  ++bins_[static_cast<std::size_t>(bin)];
  ++count_;
  sum_ += v;
  max_ = std::max(max_, v);
}

double LagHistogram::Percentile(double q) const {
  if (count_ == 0) return 0.0;
  const double rank = std::clamp(q, 0.0, 1.0) * static_cast<double>(count_);
  std::uint64_t seen = 0;
  for (int b = 0; b < kBins; ++b) {
    seen += bins_[static_cast<std::size_t>(b)];
    if (static_cast<double>(seen) >= rank && seen > 0) return std::min(max_, (b + 1) * kBinMs);
  }
  return max_;
}

void WriteTruthReplay(const std::filesystem::path& dir, const viewer::ReplayParams& params,
                      const viewer::VehicleGeometry& vehicle, const TruthLog& log) {
  if (!params.enabled) return;
  viewer::ReplayManifest manifest;
  manifest.study = "fcu_emulator";
  manifest.vehicle = vehicle;
  manifest.layers = {{viewer::Layer::kPoses}};
  viewer::ReplayWriter writer(dir, manifest);
  viewer::ReplayRecorder recorder(params, {&writer});
  for (const TruthSample& x : log.samples()) recorder.RecordPose(TruthPoseRecord(x));
  writer.Finish();
}

viewer::PoseRecord TruthPoseRecord(const TruthSample& x) {
  constexpr double kRpmToRadS = 2.0 * 3.14159265358979323846 / 60.0;
  viewer::PoseRecord r;
  r.t = x.t;
  r.true_p = x.p_W.cast<float>();
  const Eigen::Quaterniond q = x.q_WB.normalized();
  r.true_q = Eigen::Vector4d(q.w(), q.x(), q.y(), q.z()).cast<float>();
  r.v_W = x.v_W.cast<float>();
  r.omega_B = x.w_B.cast<float>();
  r.rotor_rad_s = (kRpmToRadS * x.rotor_rpm).cast<float>();
  return r;
}

}  // namespace spinner::examples
