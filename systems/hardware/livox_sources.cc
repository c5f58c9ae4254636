#include "spinner/systems/hardware/livox_sources.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "spinner/systems/framework/state.h"
#include "spinner/systems/hardware/parameter_checks.h"

namespace spinner::systems::hardware {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

using internal::CheckRate;
using internal::Invalid;
void CheckOffset(const char* block, double offset_s) {
  if (!(std::isfinite(offset_s) && std::abs(offset_s) < 9.0e9)) {
    Invalid(block, "time_offset_s", "must be finite and below 9e9 s in magnitude", offset_s);
  }
}
void CheckTransport(const char* block, const std::unique_ptr<ByteTransport>& t) {
  if (t == nullptr) throw std::invalid_argument(std::string(block) + ": parameter transport must not be null");
}
void CheckMaxDatagrams(const char* block, int n) {
  if (n < 1) Invalid(block, "max_datagrams_per_poll", "must be at least 1", n);
}

double ToSeconds(std::int64_t ns) { return static_cast<double>(ns) * 1e-9; }

}  // namespace

std::uint64_t LivoxPointStats::dropped_total() const {
  std::uint64_t total = 0;
  for (int e = 1; e < kLivoxNumDecodeErrors; ++e) total += dropped[static_cast<std::size_t>(e)];
  return total;
}

// --- LivoxFrameAssembler --------------------------------------------------------------------

LivoxFrameAssembler::LivoxFrameAssembler(const LivoxPointSourceParams& params) : params_(params) {
  const char* block = "LivoxPointSource";
  const LivoxPointSourceParams& p = params_;
  if (!(std::isfinite(p.frame_period_s) && p.frame_period_s >= 1e-3 && p.frame_period_s <= 1e3)) {
    Invalid(block, "frame_period_s", "must be in [0.001, 1000] s", p.frame_period_s);
  }
  CheckRate(block, "poll_rate_hz", p.poll_rate_hz);
  CheckOffset(block, p.time_offset_s);
  if (p.num_lines < 1 || p.num_lines > 255) Invalid(block, "num_lines", "must be in 1..255", p.num_lines);
  CheckMaxDatagrams(block, p.max_datagrams_per_poll);
  if (p.reserve_points_per_frame < 0 || p.reserve_points_per_frame > 10000000) {
    Invalid(block, "reserve_points_per_frame", "must be in 0..1e7", p.reserve_points_per_frame);
  }
  period_ns_ = std::llround(p.frame_period_s * 1e9);
  offset_ns_ = std::llround(p.time_offset_s * 1e9);
  // Enough frames for the open one, the output state and its update buffer.
  for (int i = 0; i < 3; ++i) {
    pool_.push_back(std::make_shared<PointCloud>());
    pool_.back()->points.reserve(static_cast<std::size_t>(p.reserve_points_per_frame));
  }
}

void LivoxFrameAssembler::Open(std::int64_t k) {
  open_ = nullptr;
  for (const std::shared_ptr<PointCloud>& f : pool_) {
    if (f.use_count() == 1) {  // held by the pool alone
      open_ = f;
      break;
    }
  }
  if (!open_) {
    pool_.push_back(std::make_shared<PointCloud>());
    pool_.back()->points.reserve(static_cast<std::size_t>(params_.reserve_points_per_frame));
    open_ = pool_.back();
  }
  PointCloud& f = *open_;
  f.frame_index = k;
  f.frame_start_time_s = ToSeconds(k * period_ns_ - offset_ns_);
  f.frame_duration_s = ToSeconds(period_ns_);
  f.num_emitted = 0;
  f.points.clear();
}

LivoxDecodeError LivoxFrameAssembler::Feed(const std::uint8_t* data, std::size_t size, double now) {
  ++stats_.datagrams;
  LivoxPointPacketView packet;
  const LivoxDecodeError error = DecodeLivoxPointPacket(data, size, params_.verify_crc, &packet);
  if (error != LivoxDecodeError::kNone) {
    ++stats_.dropped[static_cast<std::size_t>(error)];
    return error;
  }
  ++stats_.packets;
  stats_.last_packet_time = now;
  const LivoxHeader& h = packet.header();
  stats_.lost_packets += udp_.Observe(h.udp_cnt, h.frame_cnt);
  stats_.out_of_order = udp_.out_of_order();
  const std::uint64_t period = static_cast<std::uint64_t>(period_ns_);
  for (int i = 0; i < packet.size(); ++i) {
    const std::uint64_t t = packet.point_time_ns(i);
    const std::int64_t k = static_cast<std::int64_t>(t / period);
    const std::int64_t open_k = open_frame_index();
    if (k < open_k) {
      ++stats_.late_points;
      continue;
    }
    if (k > open_k) {
      if (open_) {
        latest_ = open_;
        ++stats_.frames;
      }
      Open(k);
    }
    ++stats_.points;
    ++open_->num_emitted;
    const LivoxRawPoint r = packet.point(i);
    if (!r.is_return()) continue;
    ++stats_.returns;
    LidarPoint q;
    q.x = static_cast<float>(r.x_mm * 1e-3);
    q.y = static_cast<float>(r.y_mm * 1e-3);
    q.z = static_cast<float>(r.z_mm * 1e-3);
    q.time_offset_s = static_cast<float>(ToSeconds(static_cast<std::int64_t>(t - static_cast<std::uint64_t>(k) * period)));
    q.reflectivity = r.reflectivity;
    q.line = static_cast<std::uint8_t>(i % params_.num_lines);
    q.tag = r.tag;
    open_->points.push_back(q);
  }
  return LivoxDecodeError::kNone;
}

int LivoxFrameAssembler::Poll(ByteTransport* transport, double now) {
  int read = 0;
  for (; read < params_.max_datagrams_per_poll; ++read) {
    const std::size_t n = transport->Receive(buffer_.data(), buffer_.size());
    if (n == 0) break;
    Feed(buffer_.data(), n, now);
  }
  return read;
}

// --- LivoxPointSource -----------------------------------------------------------------------
// Discrete state: counters' layout, with the last packet's poll time (0 before one) at kAge.

LivoxPointSource::LivoxPointSource(std::unique_ptr<ByteTransport> transport, const LivoxPointSourceParams& params)
    : transport_(std::move(transport)), params_(params) {
  CheckTransport("LivoxPointSource", transport_);
  assembler_ = std::make_unique<LivoxFrameAssembler>(params_);
  DeclareAbstractOutputPort("point_cloud", &LivoxPointSource::CalcPointCloud, PointCloud{},
                            OutputDependence::kStateOnly);
  DeclareVectorOutputPort("counters", kSize, &LivoxPointSource::CalcCounters, OutputDependence::kStateOnly);
  frame_state_ = DeclareAbstractState(FramePtr(std::make_shared<const PointCloud>()));
  DeclareDiscreteState(kSize);
  DeclarePeriodicUnrestrictedUpdateEvent(1.0 / params_.poll_rate_hz, 0.0, &LivoxPointSource::Update);
}

void LivoxPointSource::Update(const Context& context, State* next) const {
  assembler_->Poll(transport_.get(), context.get_time());
  const FramePtr& latest = assembler_->latest_frame();
  FramePtr& frame = next->get_mutable_abstract_state<FramePtr>(frame_state_);
  if (latest && frame != latest) frame = latest;
  const LivoxPointStats& s = assembler_->stats();
  Eigen::VectorXd& x = next->get_mutable_discrete_state(0);
  x[kAge] = s.packets > 0 ? s.last_packet_time : 0.0;
  x[kPackets] = static_cast<double>(s.packets);
  x[kPoints] = static_cast<double>(s.points);
  x[kReturns] = static_cast<double>(s.returns);
  x[kFrames] = static_cast<double>(s.frames);
  x[kLost] = static_cast<double>(s.lost_packets);
  x[kOutOfOrder] = static_cast<double>(s.out_of_order);
  x[kLate] = static_cast<double>(s.late_points);
  for (int e = 1; e < kLivoxNumDecodeErrors; ++e) {
    x[kTooShort + e - 1] = static_cast<double>(s.dropped[static_cast<std::size_t>(e)]);
  }
}

void LivoxPointSource::CalcPointCloud(const Context& context, PointCloud* out) const {
  *out = *context.get_abstract_state<FramePtr>(frame_state_);
}

void LivoxPointSource::CalcCounters(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  *y = x;
  (*y)[kAge] = x[kPackets] > 0.0 ? context.get_time() - x[kAge] : kInf;
}

// --- LivoxImuSource -------------------------------------------------------------------------
// Discrete state: [t, gyro (3), accel (3), count, arrival time, counters (kSize)]; t and the
// arrival time are 0 until count > 0 (discrete state must be finite; the -inf/+inf of the
// outputs before a sample are computed, not stored).

namespace {
constexpr int kImuCount = 7, kImuArrival = 8, kImuCounters = 9;
}  // namespace

struct LivoxImuSource::Receiver {
  std::array<std::uint8_t, 2048> buffer{};
  LivoxUdpCounter udp;
  std::array<std::uint64_t, kLivoxNumDecodeErrors> dropped{};
  std::uint64_t packets = 0;
  LivoxHeader header;
  LivoxImuSample sample;
  double arrival = 0.0;
};

LivoxImuSource::LivoxImuSource(std::unique_ptr<ByteTransport> transport, const LivoxImuSourceParams& params)
    : transport_(std::move(transport)), receiver_(std::make_shared<Receiver>()), params_(params) {
  const char* block = "LivoxImuSource";
  CheckTransport(block, transport_);
  CheckRate(block, "poll_rate_hz", params_.poll_rate_hz);
  CheckOffset(block, params_.time_offset_s);
  if (!(std::isfinite(params_.g_m_s2) && params_.g_m_s2 > 0.0)) {
    Invalid(block, "g_m_s2", "must be finite and positive", params_.g_m_s2);
  }
  CheckMaxDatagrams(block, params_.max_datagrams_per_poll);
  DeclareDiscreteState(kImuCounters + kSize);
  DeclareVectorOutputPort("imu_stamped", 7, &LivoxImuSource::CalcImu, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("sample_count", 1, &LivoxImuSource::CalcCount, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("sample_age", 1, &LivoxImuSource::CalcAge, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("counters", kSize, &LivoxImuSource::CalcCounters, OutputDependence::kStateOnly);
  DeclarePeriodicDiscreteUpdateEvent(1.0 / params_.poll_rate_hz, 0.0, &LivoxImuSource::Update);
}

void LivoxImuSource::Update(const Context& context, DiscreteValues* next) const {
  Receiver& r = *receiver_;
  for (int i = 0; i < params_.max_datagrams_per_poll; ++i) {
    const std::size_t n = transport_->Receive(r.buffer.data(), r.buffer.size());
    if (n == 0) break;
    LivoxHeader h;
    LivoxImuSample s;
    const LivoxDecodeError e = DecodeLivoxImuPacket(r.buffer.data(), n, params_.verify_crc, &h, &s);
    if (e != LivoxDecodeError::kNone) {
      ++r.dropped[static_cast<std::size_t>(e)];
      continue;
    }
    ++r.packets;
    r.udp.Observe(h.udp_cnt, h.frame_cnt);
    r.header = h;
    r.sample = s;
    r.arrival = context.get_time();
  }
  Eigen::VectorXd& x = next->get_mutable_vector(0);
  if (static_cast<double>(r.packets) != x[kImuCount]) {
    const std::int64_t offset_ns = std::llround(params_.time_offset_s * 1e9);
    x[0] = ToSeconds(static_cast<std::int64_t>(r.header.timestamp_ns) - offset_ns);
    for (int k = 0; k < 3; ++k) {
      x[1 + k] = r.sample.gyro_rad_s[k];
      x[4 + k] = params_.g_m_s2 * static_cast<double>(r.sample.accel_g[k]);
    }
    x[kImuCount] = static_cast<double>(r.packets);
    x[kImuArrival] = r.arrival;
  }
  x[kImuCounters + kPackets] = static_cast<double>(r.packets);
  x[kImuCounters + kLost] = static_cast<double>(r.udp.lost());
  x[kImuCounters + kOutOfOrder] = static_cast<double>(r.udp.out_of_order());
  for (int e = 1; e < kLivoxNumDecodeErrors; ++e) {
    x[kImuCounters + kTooShort + e - 1] = static_cast<double>(r.dropped[static_cast<std::size_t>(e)]);
  }
}

void LivoxImuSource::CalcImu(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  *y = x.head(7);
  if (x[kImuCount] == 0.0) (*y)[0] = -kInf;
}
void LivoxImuSource::CalcCount(const Context& context, Eigen::VectorXd* y) const {
  (*y)[0] = context.get_discrete_state(0)[kImuCount];
}
void LivoxImuSource::CalcAge(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  (*y)[0] = x[kImuCount] > 0.0 ? context.get_time() - x[kImuArrival] : kInf;
}
void LivoxImuSource::CalcCounters(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment(kImuCounters, kSize);
}

}  // namespace spinner::systems::hardware
