#include "spinner/systems/sensors/lidar.h"

#include <algorithm>
#include <atomic>
#include <cstring>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/sensors/lidar_pattern.h"
#include "spinner/systems/sensors/noise.h"
#include "spinner/common/worker_pool.h"

namespace spinner::systems {
namespace {
constexpr double kPi = 3.14159265358979323846;
}  // namespace

Eigen::Quaterniond LidarTiltRotation(double tilt_deg) {
  return Eigen::Quaterniond(Eigen::AngleAxisd(tilt_deg * kPi / 180.0, Eigen::Vector3d::UnitY()));
}


/// Per-context buffers (scratch): reused every frame.
struct Lidar::Workspace {
  std::vector<float> intervals;                       // kIntervalStride floats per pose interval
  std::vector<Eigen::Isometry3d> poses;               // S + 1 body poses of the frame
  std::vector<int> counts;                            // returns per chunk (threads)
  std::vector<int> self_counts;                       // self returns per chunk (threads)
  std::vector<std::shared_ptr<PointCloud>> frames;    // recycled frames
};

namespace {

constexpr int kChunk = internal::kLidarChunk;
constexpr int kIntervalStride = 20;  // floats per pose interval (see CastChunk)
constexpr int kHistoryStride = 8;  // t, p (3), q (w, x, y, z)

using FramePtr = std::shared_ptr<const PointCloud>;

[[noreturn]] void Invalid(const std::string& name, const std::string& why) {
  throw std::invalid_argument("Lidar: parameter " + name + " " + why);
}

std::string Num(double v) {
  std::ostringstream os;
  os.precision(12);
  os << v;
  return os.str();
}

/// n / d as an integer if it is one (relative 1e-9), else -1.
long long IntegerRatio(double n, double d) {
  const double r = n / d;
  const double k = std::round(r);
  if (k < 1.0 || std::abs(r - k) > 1e-9 * k) return -1;
  return static_cast<long long>(k);
}

}  // namespace

Lidar::Lidar(const physics::Scene& scene, const LidarParams& params) : scene_(scene), params_(params) {
  const LidarParams& p = params_;
  if (!scene.is_committed()) throw std::invalid_argument("Lidar: the scene is not committed (call Scene::Commit())");
  if (!(p.elevation_min_deg > -90.0 && p.elevation_max_deg < 90.0 && p.elevation_min_deg < p.elevation_max_deg)) {
    Invalid("elevation_min_deg/elevation_max_deg", "must satisfy -90 < min < max < 90, got " +
                                                       Num(p.elevation_min_deg) + " and " + Num(p.elevation_max_deg));
  }
  if (!(std::isfinite(p.points_per_second) && p.points_per_second > 0.0)) {
    Invalid("points_per_second", "must be positive, got " + Num(p.points_per_second));
  }
  if (!(std::isfinite(p.frame_rate_hz) && p.frame_rate_hz > 0.0)) {
    Invalid("frame_rate_hz", "must be positive, got " + Num(p.frame_rate_hz));
  }
  const long long per_frame = IntegerRatio(p.points_per_second, p.frame_rate_hz);
  if (per_frame < 1 || per_frame > (1 << 26)) {
    Invalid("points_per_second", "/ frame_rate_hz must be a whole number of pulses per frame (at most 2^26), got " +
                                     Num(p.points_per_second / p.frame_rate_hz));
  }
  pulses_per_frame_ = static_cast<int>(per_frame);
  if (!(std::isfinite(p.pose_sample_rate_hz) && p.pose_sample_rate_hz > 0.0)) {
    Invalid("pose_sample_rate_hz", "must be positive, got " + Num(p.pose_sample_rate_hz));
  }
  const long long samples = IntegerRatio(p.pose_sample_rate_hz, p.frame_rate_hz);
  if (samples < 1 || samples > 100000) {
    Invalid("pose_sample_rate_hz", "must be a whole multiple of frame_rate_hz (" + Num(p.frame_rate_hz) + " Hz), got " +
                                       Num(p.pose_sample_rate_hz));
  }
  samples_per_frame_ = static_cast<int>(samples);
  if (p.num_lines < 1 || p.num_lines > 128) Invalid("num_lines", "must be in [1, 128], got " + std::to_string(p.num_lines));
  if (!(std::isfinite(p.head_rate_hz) && p.head_rate_hz >= 0.0)) Invalid("head_rate_hz", "must be >= 0, got " + Num(p.head_rate_hz));
  if (!(std::isfinite(p.elevation_rate_hz) && p.elevation_rate_hz >= 0.0)) {
    Invalid("elevation_rate_hz", "must be >= 0, got " + Num(p.elevation_rate_hz));
  }
  if (!(std::isfinite(p.range_min_m) && p.range_min_m >= 0.0)) Invalid("range_min_m", "must be >= 0, got " + Num(p.range_min_m));
  if (!(std::isfinite(p.range_max_m) && p.range_max_m > p.range_min_m)) {
    Invalid("range_max_m", "must be greater than range_min_m, got " + Num(p.range_max_m));
  }
  if (!(p.reference_reflectivity > 0.0 && p.reference_reflectivity <= 1.0)) {
    Invalid("reference_reflectivity", "must be in (0, 1], got " + Num(p.reference_reflectivity));
  }
  if (!(std::isfinite(p.range_noise_m) && p.range_noise_m >= 0.0)) Invalid("range_noise_m", "must be >= 0, got " + Num(p.range_noise_m));
  if (!(std::isfinite(p.angular_noise_deg) && p.angular_noise_deg >= 0.0)) {
    Invalid("angular_noise_deg", "must be >= 0, got " + Num(p.angular_noise_deg));
  }
  if (!(p.dropout_probability >= 0.0 && p.dropout_probability <= 1.0)) {
    Invalid("dropout_probability", "must be in [0, 1], got " + Num(p.dropout_probability));
  }
  if (!p.p_BS_m.allFinite()) Invalid("p_BS_m", "must be finite");
  const double qn = p.q_BS.norm();
  if (!(std::isfinite(qn) && std::abs(qn - 1.0) < 1e-6)) Invalid("q_BS", "must be a unit quaternion, has norm " + Num(qn));
  params_.q_BS.normalize();
  if (p.num_threads < 1 || p.num_threads > 64) Invalid("num_threads", "must be in [1, 64], got " + std::to_string(p.num_threads));

  head_increment_ = internal::TurnIncrement(p.head_rate_hz / p.points_per_second);
  elevation_increment_ = internal::TurnIncrement(p.elevation_rate_hz / p.points_per_second);
  key_noise_ = StreamKey(p.seed, 0x4C494441520001ull);
  key_jitter_ = StreamKey(p.seed, 0x4C494441520003ull);
  key_blades_ = StreamKey(p.seed, 0x4C494441520004ull);
  if (!p.extrinsic_error_rad.allFinite() || !p.extrinsic_error_m.allFinite()) {
    Invalid("extrinsic_error_rad/extrinsic_error_m", "must be finite");
  }
  if (!(p.extrinsic_error_rad.norm() < kPi)) {
    Invalid("extrinsic_error_rad", "must be a rotation vector shorter than pi, got " + Num(p.extrinsic_error_rad.norm()));
  }
  ValidateLidarSelfReturnParams(p.self_returns);
  Eigen::Vector3d p_true;
  Eigen::Quaterniond q_true;
  LidarTrueMount(p, &p_true, &q_true);
  X_BS_true_.linear() = q_true.toRotationMatrix();
  X_BS_true_.translation() = p_true;
  max_range_cap_m_ = p.range_max_m * std::pow(1.0 / p.reference_reflectivity, 0.25);

  const double e_min = p.elevation_min_deg * kPi / 180.0, e_max = p.elevation_max_deg * kPi / 180.0;
  elevation_center_rad_ = 0.5 * (e_max + e_min);
  elevation_amplitude_rad_ = 0.5 * (e_max - e_min);
  if (p.num_threads > 1) pool_ = std::make_unique<WorkerPool>(p.num_threads);
  for (int m = 0; m < scene.num_meshes(); ++m) reflectivity_.push_back(scene.mesh(m).reflectivity);

  DeclareVectorInputPort("pose", 7);
  DeclareAbstractOutputPort("point_cloud", &Lidar::CalcPointCloud, PointCloud{}, OutputDependence::kStateOnly);
  Eigen::VectorXd history = Eigen::VectorXd::Zero(kHistoryStride * samples_per_frame_);
  for (int j = 0; j < samples_per_frame_; ++j) {
    history[kHistoryStride * j] = -1.0;     // no sample yet
    history[kHistoryStride * j + 4] = 1.0;  // q = identity
  }
  history_group_ = DeclareDiscreteState(history);
  frame_state_ = DeclareAbstractState(FramePtr(std::make_shared<const PointCloud>()));
  workspace_scratch_ = DeclareScratch(Workspace{});
  DeclarePeriodicDiscreteUpdateEvent(1.0 / p.pose_sample_rate_hz, 0.0, &Lidar::RecordPose);
  DeclarePeriodicUnrestrictedUpdateEvent(1.0 / p.frame_rate_hz, 0.0, &Lidar::FrameEvent);
}

Lidar::~Lidar() = default;

void LidarTrueMount(const LidarParams& p, Eigen::Vector3d* p_BS_m, Eigen::Quaterniond* q_BS) {
  *p_BS_m = p.p_BS_m;
  *q_BS = p.q_BS;
  const double angle = p.extrinsic_error_rad.norm();
  if (angle > 0.0) *q_BS = (p.q_BS * Eigen::Quaterniond(Eigen::AngleAxisd(angle, p.extrinsic_error_rad / angle))).normalized();
  if (!p.extrinsic_error_m.isZero(0.0)) *p_BS_m = p.p_BS_m + p.q_BS * p.extrinsic_error_m;
}

Eigen::Isometry3d Lidar::X_BS_nominal() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = params_.q_BS.toRotationMatrix();
  X.translation() = params_.p_BS_m;
  return X;
}

Eigen::Isometry3d Lidar::X_BS() const { return X_BS_true_; }

bool Lidar::InFieldOfView(const Eigen::Vector3d& d) const {
  const double el = std::atan2(d.z(), std::hypot(d.x(), d.y())) * 180.0 / kPi;
  return el >= params_.elevation_min_deg && el <= params_.elevation_max_deg;
}

namespace {

/// Directions and origins in W of pulses [q0, q1) of a chunk, all in pose
/// interval iv (see CastChunk): R_WS(t) d_S with R_WS(t) = R_j Exp(s angle k)
/// by Rodrigues' formula, s = (i - i_j) r. Element-wise, so it vectorizes.
template <bool kSmallAngle>
void PoseRange(int q0, int q1, float first_pulse, float interval_start, float r, const float* iv, const float* sx,
               const float* sy, const float* sz, float* ox, float* oy, float* oz, float* wx, float* wy, float* wz) {
  const float R00 = iv[0], R01 = iv[1], R02 = iv[2], R10 = iv[3], R11 = iv[4], R12 = iv[5], R20 = iv[6],
              R21 = iv[7], R22 = iv[8];
  const float kx = iv[9], ky = iv[10], kz = iv[11], angle = iv[12];
  const float o0 = iv[13], o1 = iv[14], o2 = iv[15], v0 = iv[16], v1 = iv[17], v2 = iv[18];
  for (int q = q0; q < q1; ++q) {
    const float s = (first_pulse + static_cast<float>(q) - interval_start) * r;
    const float a = s * angle;
    float sin_a, vers_a;  // sin(a), 1 - cos(a)
    if (kSmallAngle) {
      const float a2 = a * a;
      sin_a = a * (1.0f - a2 * (1.0f / 6.0f) * (1.0f - a2 * (1.0f / 20.0f) * (1.0f - a2 * (1.0f / 42.0f))));
      vers_a = 0.5f * a2 * (1.0f - a2 * (1.0f / 12.0f) * (1.0f - a2 * (1.0f / 30.0f) * (1.0f - a2 * (1.0f / 56.0f))));
    } else {
      sin_a = std::sin(a);
      vers_a = 1.0f - std::cos(a);
    }
    const float dx = sx[q], dy = sy[q], dz = sz[q];
    const float kd = kx * dx + ky * dy + kz * dz;
    const float vx = dx + sin_a * (ky * dz - kz * dy) + vers_a * (kd * kx - dx);
    const float vy = dy + sin_a * (kz * dx - kx * dz) + vers_a * (kd * ky - dy);
    const float vz = dz + sin_a * (kx * dy - ky * dx) + vers_a * (kd * kz - dz);
    wx[q] = R00 * vx + R01 * vy + R02 * vz;
    wy[q] = R10 * vx + R11 * vy + R12 * vz;
    wz[q] = R20 * vx + R21 * vy + R22 * vz;
    ox[q] = o0 + s * v0;
    oy[q] = o1 + s * v1;
    oz[q] = o2 + s * v2;
  }
}

}  // namespace

int Lidar::CastChunk(std::int64_t frame, int begin, int m, const float* intervals, LidarPoint* out,
                     int* self_returns) const {
  const LidarParams& p = params_;
  const double pulse_to_sample = p.pose_sample_rate_hz / p.points_per_second;
  const int S = samples_per_frame_;
  const std::uint64_t n0 = static_cast<std::uint64_t>(frame) * static_cast<std::uint64_t>(pulses_per_frame_) +
                           static_cast<std::uint64_t>(begin);
  const float jitter = static_cast<float>(p.angular_noise_deg * kPi / 180.0);

  alignas(64) float sx[kChunk], sy[kChunk], sz[kChunk];
  alignas(64) float ox[kChunk], oy[kChunk], oz[kChunk];
  alignas(64) float wx[kChunk], wy[kChunk], wz[kChunk];
  physics::RayBatchHit hits[kChunk];

  // 1. The pattern: unit directions in S, and optional beam jitter.
  std::uint8_t lines[kChunk];
  PatternChunk(n0, m, sx, sy, sz, lines);
  if (jitter > 0.0f) {
    for (int q = 0; q < m; ++q) {
      const std::uint64_t n = n0 + static_cast<std::uint64_t>(q);
      float dx = sx[q] + jitter * static_cast<float>(GaussianFromBits(RandomBits(key_jitter_, 3 * n)));
      float dy = sy[q] + jitter * static_cast<float>(GaussianFromBits(RandomBits(key_jitter_, 3 * n + 1)));
      float dz = sz[q] + jitter * static_cast<float>(GaussianFromBits(RandomBits(key_jitter_, 3 * n + 2)));
      const float inv = 1.0f / std::sqrt(dx * dx + dy * dy + dz * dz);
      sx[q] = dx * inv;
      sy[q] = dy * inv;
      sz[q] = dz * inv;
    }
  }
  // 2. The pose at each pulse's time, one pose interval at a time.
  for (int q = 0; q < m;) {
    int j = static_cast<int>(static_cast<double>(begin + q) * pulse_to_sample);
    if (j >= S) j = S - 1;
    int q1 = q + 1;
    while (q1 < m && (j == S - 1 || static_cast<int>(static_cast<double>(begin + q1) * pulse_to_sample) == j)) ++q1;
    const float* iv = intervals + kIntervalStride * j;
    const float start = static_cast<float>(j / pulse_to_sample);
    if (iv[12] <= 0.5f) {
      PoseRange<true>(q, q1, static_cast<float>(begin), start, static_cast<float>(pulse_to_sample), iv, sx, sy, sz,
                      ox, oy, oz, wx, wy, wz);
    } else {
      PoseRange<false>(q, q1, static_cast<float>(begin), start, static_cast<float>(pulse_to_sample), iv, sx, sy, sz,
                       ox, oy, oz, wx, wy, wz);
    }
    q = q1;
  }
  // 3. The rays.
  scene_.CastRays(m, physics::RayBatch{ox, oy, oz, wx, wy, wz}, 0.0f, static_cast<float>(max_range_cap_m_), hits);
  // 3b. The vehicle's own arms and rotors, in B from the true mount (the same for every pose).
  const bool self = p.self_returns.enabled;
  alignas(64) float self_range[kChunk];
  if (self) {
    const Eigen::Matrix3d R_BS = X_BS_true_.linear();
    const Eigen::Vector3d o_B = X_BS_true_.translation();
    const size_t hubs = p.self_returns.hubs_B_m.size();
    double uniforms[8] = {};
    for (int q = 0; q < m; ++q) {
      const std::uint64_t n = n0 + static_cast<std::uint64_t>(q);
      for (size_t i = 0; i < hubs && i < 8; ++i) {
        uniforms[i] = UniformFromBits(RandomBits(key_blades_, 8 * n + static_cast<std::uint64_t>(i)));
      }
      const Eigen::Vector3d d_B = (R_BS * Eigen::Vector3d(sx[q], sy[q], sz[q])).normalized();
      const double t = IntersectSelf(p.self_returns, o_B, d_B, uniforms);
      self_range[q] = std::isfinite(t) ? static_cast<float>(t) : std::numeric_limits<float>::infinity();
    }
  }
  const float self_rho = static_cast<float>(p.self_returns.reflectivity);
  // 4. Detection, dropouts, noise, the points.
  const float range_min = static_cast<float>(p.range_min_m);
  const float inv_ref2 = static_cast<float>(1.0 / (p.range_max_m * p.range_max_m));
  const float rho_ref2 = static_cast<float>(p.reference_reflectivity * p.reference_reflectivity);
  const float sigma = static_cast<float>(p.range_noise_m);
  // P(low 32 bits < threshold) = dropout_probability (to 2^-32).
  const std::uint64_t drop_threshold = static_cast<std::uint64_t>(std::ldexp(p.dropout_probability, 32));
  const float dt = static_cast<float>(1.0 / p.points_per_second);
  const float* reflect = reflectivity_.data();
  int count = 0;
  int self_count = 0;
  for (int q = 0; q < m; ++q) {
    const physics::RayBatchHit& h = hits[q];
    const bool self_hit = self && self_range[q] < (h.mesh >= 0 ? h.t : std::numeric_limits<float>::infinity());
    float r, rho, nd, ng2;
    if (self_hit) {  // normal incidence: at these ranges any surface is detected
      r = self_range[q];
      rho = self_rho;
      nd = 1.0f;
      ng2 = 1.0f;
    } else {
      if (h.mesh < 0) continue;
      r = h.t;
      rho = reflect[h.mesh];
      nd = h.ng[0] * wx[q] + h.ng[1] * wy[q] + h.ng[2] * wz[q];
      ng2 = h.ng[0] * h.ng[0] + h.ng[1] * h.ng[1] + h.ng[2] * h.ng[2];
    }
    if (r < range_min) continue;
    const float x2 = r * r * inv_ref2;
    const float x4 = x2 * x2;
    // rho cos(theta) >= rho_ref (r / r_ref)^4, squared (both sides >= 0).
    if (rho * rho * nd * nd < rho_ref2 * x4 * x4 * ng2) continue;
    // One draw per return: its low 32 bits decide the dropout, its high 32 bits the noise.
    const std::uint64_t bits = RandomBits(key_noise_, n0 + static_cast<std::uint64_t>(q));
    if (static_cast<std::uint32_t>(bits) < drop_threshold) continue;
    const float rm = r + sigma * FastGaussianFromBits32(static_cast<std::uint32_t>(bits >> 32));
    if (rm < range_min) continue;
    LidarPoint& point = out[count++];
    point.x = rm * sx[q];
    point.y = rm * sy[q];
    point.z = rm * sz[q];
    point.time_offset_s = static_cast<float>(begin + q) * dt;
    point.reflectivity = static_cast<std::uint8_t>(std::min(255.0f, 150.0f * rho + 0.5f));
    point.line = lines[q];
    point.tag = 0;
    if (self_hit) ++self_count;
  }
  *self_returns += self_count;
  return count;
}

namespace {

struct FrameTask {
  const Lidar* lidar;
  std::int64_t frame;
  const float* intervals;
  int pulses;
  int chunks;
  LidarPoint* points;  // chunk c writes its returns at points + c * kChunk
  int* counts;
  int* self_counts;
  std::atomic<int> next{0};
  int (Lidar::*cast)(std::int64_t, int, int, const float*, LidarPoint*, int*) const;
};

}  // namespace

void Lidar::CastFrameImpl(std::int64_t frame, const std::vector<Eigen::Isometry3d>& poses_WB, Workspace* ws,
                          PointCloud* cloud) const {
  const int S = samples_per_frame_;
  const Eigen::Isometry3d X_BS_mount = X_BS();
  ws->intervals.resize(static_cast<size_t>(kIntervalStride * S));
  Eigen::Isometry3d X_WS0 = poses_WB[0] * X_BS_mount;
  for (int j = 0; j < S; ++j) {
    const Eigen::Isometry3d X_WS1 = poses_WB[static_cast<size_t>(j + 1)] * X_BS_mount;
    // The interval's rotation in S at t_j: R_WS1 = R_WS0 Exp(angle axis).
    const Eigen::AngleAxisd step(Eigen::Matrix3d(X_WS0.linear().transpose() * X_WS1.linear()));
    float* iv = ws->intervals.data() + kIntervalStride * j;
    for (int r = 0; r < 3; ++r) {
      for (int k = 0; k < 3; ++k) iv[3 * r + k] = static_cast<float>(X_WS0.linear()(r, k));
      iv[9 + r] = static_cast<float>(step.axis()[r]);
      iv[13 + r] = static_cast<float>(X_WS0.translation()[r]);
      iv[16 + r] = static_cast<float>(X_WS1.translation()[r] - X_WS0.translation()[r]);
    }
    iv[12] = static_cast<float>(step.angle());
    iv[19] = 0.0f;
    X_WS0 = X_WS1;
  }
  const double T = 1.0 / params_.frame_rate_hz;
  cloud->frame_index = frame;
  cloud->frame_start_time_s = static_cast<double>(frame) * T;
  cloud->frame_duration_s = T;
  cloud->num_emitted = pulses_per_frame_;
  // Room for every pulse; only the elements beyond the last frame's size are initialized.
  std::vector<LidarPoint>& points = cloud->points;
  points.resize(static_cast<size_t>(pulses_per_frame_));
  const int chunks = (pulses_per_frame_ + kChunk - 1) / kChunk;
  cloud->num_self_returns = 0;
  if (!pool_) {
    int total = 0, self_returns = 0;
    for (int c = 0; c < chunks; ++c) {
      const int begin = c * kChunk;
      total += CastChunk(frame, begin, std::min(kChunk, pulses_per_frame_ - begin), ws->intervals.data(),
                         points.data() + total, &self_returns);
    }
    points.resize(static_cast<size_t>(total));
    cloud->num_self_returns = self_returns;
    return;
  }
  // Threads take chunks as they come (the cost of a ray varies across the
  // frame); each writes at its chunk's own place, compacted in order after.
  ws->counts.resize(static_cast<size_t>(chunks));
  ws->self_counts.assign(static_cast<size_t>(chunks), 0);
  FrameTask task;
  task.lidar = this;
  task.frame = frame;
  task.intervals = ws->intervals.data();
  task.pulses = pulses_per_frame_;
  task.chunks = chunks;
  task.points = points.data();
  task.counts = ws->counts.data();
  task.self_counts = ws->self_counts.data();
  task.cast = &Lidar::CastChunk;
  pool_->Run(
      [](void* arg, int) {
        FrameTask& k = *static_cast<FrameTask*>(arg);
        for (int c = k.next.fetch_add(1, std::memory_order_relaxed); c < k.chunks;
             c = k.next.fetch_add(1, std::memory_order_relaxed)) {
          const int begin = c * kChunk;
          k.counts[c] = (k.lidar->*k.cast)(k.frame, begin, std::min(kChunk, k.pulses - begin), k.intervals,
                                           k.points + begin, k.self_counts + c);
        }
      },
      &task);
  size_t total = 0;
  for (int c = 0; c < chunks; ++c) {
    const size_t n = static_cast<size_t>(ws->counts[static_cast<size_t>(c)]);
    if (total != static_cast<size_t>(c) * kChunk && n > 0) {
      std::memmove(points.data() + total, points.data() + static_cast<size_t>(c) * kChunk, n * sizeof(LidarPoint));
    }
    total += n;
    cloud->num_self_returns += ws->self_counts[static_cast<size_t>(c)];
  }
  points.resize(total);
}

void Lidar::CastFrame(std::int64_t frame, const std::vector<Eigen::Isometry3d>& poses_WB, PointCloud* cloud) const {
  if (frame < 0) throw std::invalid_argument("Lidar::CastFrame: frame_index must be >= 0, got " + std::to_string(frame));
  if (static_cast<int>(poses_WB.size()) != samples_per_frame_ + 1) {
    throw std::invalid_argument("Lidar::CastFrame: expected " + std::to_string(samples_per_frame_ + 1) +
                                " poses (pose_sample_rate_hz / frame_rate_hz + 1), got " +
                                std::to_string(poses_WB.size()));
  }
  Workspace ws;
  CastFrameImpl(frame, poses_WB, &ws, cloud);
}

void Lidar::RecordPose(const Context& context, DiscreteValues* next) const {
  const double t = context.get_time();
  const Eigen::VectorXd& pose = get_input_port(0).Eval(context);
  const long long k = std::llround(t * params_.pose_sample_rate_hz);
  const long long j = ((k % samples_per_frame_) + samples_per_frame_) % samples_per_frame_;
  Eigen::VectorXd& h = next->get_mutable_vector(history_group_);
  double* slot = h.data() + kHistoryStride * j;
  slot[0] = t;
  for (int i = 0; i < 7; ++i) slot[1 + i] = pose[i];
}

namespace {

Eigen::Isometry3d PoseFrom(const double* p) {
  Eigen::Quaterniond q(p[3], p[4], p[5], p[6]);
  const double n = q.norm();
  if (!(n > 0.0) || !std::isfinite(n)) {
    throw std::runtime_error("Lidar: the pose input has a zero or non-finite quaternion");
  }
  q.coeffs() /= n;
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(p[0], p[1], p[2]);
  return X;
}

}  // namespace

void Lidar::FrameEvent(const Context& context, State* next) const {
  const double t = context.get_time();
  const std::int64_t frame = std::llround(t * params_.frame_rate_hz) - 1;
  if (frame < 0) return;
  const int S = samples_per_frame_;
  const double T = 1.0 / params_.frame_rate_hz, h = 1.0 / params_.pose_sample_rate_hz;
  const Eigen::VectorXd& history = context.get_discrete_state(history_group_);
  Workspace& ws = context.get_mutable_scratch<Workspace>(workspace_scratch_);
  ws.poses.resize(static_cast<size_t>(S + 1));
  const double t0 = static_cast<double>(frame) * T;
  for (int j = 0; j < S; ++j) {
    const double* slot = history.data() + kHistoryStride * j;
    const double expected = t0 + j * h;
    if (!(std::abs(slot[0] - expected) <= 1e-9 * std::max(1.0, std::abs(expected)))) return;  // incomplete
    ws.poses[static_cast<size_t>(j)] = PoseFrom(slot + 1);
  }
  const Eigen::VectorXd& pose = get_input_port(0).Eval(context);
  ws.poses[static_cast<size_t>(S)] = PoseFrom(pose.data());

  // A recycled frame nobody else holds, or a new one.
  std::shared_ptr<PointCloud> cloud;
  for (const std::shared_ptr<PointCloud>& f : ws.frames) {
    if (f.use_count() == 1) {
      cloud = f;
      break;
    }
  }
  if (!cloud) {
    cloud = std::make_shared<PointCloud>();
    ws.frames.push_back(cloud);
  }
  CastFrameImpl(frame, ws.poses, &ws, cloud.get());
  next->get_mutable_abstract_state<FramePtr>(frame_state_) = cloud;
}

void Lidar::CalcPointCloud(const Context& context, PointCloud* out) const {
  *out = *context.get_abstract_state<FramePtr>(frame_state_);
}

}  // namespace spinner::systems
