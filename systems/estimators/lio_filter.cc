#include "spinner/systems/estimators/lio_filter.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Eigenvalues>
#include <Eigen/LU>

namespace spinner::systems::estimators {
namespace {

// The IMU poses kept for de-skew: a frame that does not come (or comes late) must not grow
// the buffer, so poses older than kPoseHistory_s are dropped once it is full.
constexpr int kPoseBufferSamples = 512;
constexpr double kPoseHistory_s = 1.0;

void CheckPositive(double v, const char* name) {
  if (!(std::isfinite(v) && v > 0.0)) {
    std::ostringstream os;
    os << "LioFilter: parameter " << name << " must be positive and finite, got " << v;
    throw std::invalid_argument(os.str());
  }
}

void CheckFinite(const ImuSample& s) {
  const char* bad = !std::isfinite(s.t) ? "t" : !s.gyro.allFinite() ? "gyro" : !s.accel.allFinite() ? "accel" : nullptr;
  if (bad != nullptr) throw std::invalid_argument(std::string("LioFilter::AddImu: sample field ") + bad + " is not finite");
}

const LioParams& Checked(const LioParams& p) {
  CheckPositive(p.scan_leaf_m, "scan_leaf_m");
  CheckPositive(p.max_range_m, "max_range_m");
  CheckPositive(p.map_radius_m, "map_radius_m");
  CheckPositive(p.convergence_eps, "convergence_eps");
  CheckPositive(p.research_step_m, "research_step_m");
  CheckPositive(p.max_neighbor_distance_m, "max_neighbor_distance_m");
  CheckPositive(p.plane_threshold_m, "plane_threshold_m");
  CheckPositive(p.residual_gate_m, "residual_gate_m");
  CheckPositive(p.point_sigma_m, "point_sigma_m");
  for (const auto& [v, name] : {std::pair{p.init_sigma_p, "init_sigma_p"}, {p.init_sigma_v, "init_sigma_v"},
                                {p.init_sigma_theta, "init_sigma_theta"}, {p.init_sigma_bg, "init_sigma_bg"},
                                {p.init_sigma_ba, "init_sigma_ba"}, {p.init_sigma_g, "init_sigma_g"}}) {
    CheckPositive(v, name);
  }
  if (p.max_iterations < 1) throw std::invalid_argument("LioFilter: parameter max_iterations must be >= 1");
  if (p.num_neighbors < 3) throw std::invalid_argument("LioFilter: parameter num_neighbors must be >= 3");
  if (p.min_matched_points < 6) throw std::invalid_argument("LioFilter: parameter min_matched_points must be >= 6");
  if (p.rest_samples < 0) throw std::invalid_argument("LioFilter: parameter rest_samples must be >= 0");
  if (!p.rest_position_W.allFinite()) throw std::invalid_argument("LioFilter: parameter rest_position_W must be finite");
  return p;
}

}  // namespace

LioFilter::LioFilter(const LioParams& params)
    : params_(Checked(params)),
      imu_(kPoseBufferSamples, params.imu_noise),
      deskewer_(params.X_IL),
      downsampler_(params.scan_leaf_m, params.min_range_m, params.max_range_m),
      map_(params.map) {
  rest_.reserve(static_cast<size_t>(params_.rest_samples));
  deskewed_.points.reserve(static_cast<size_t>(params_.reserve_points));
  points_L_.reserve(static_cast<size_t>(params_.reserve_points));
  points_W_.reserve(static_cast<size_t>(params_.reserve_points));
  neighbors_.resize(static_cast<size_t>(params_.num_neighbors));
  planes_.reserve(static_cast<size_t>(params_.reserve_points));
  has_plane_.reserve(static_cast<size_t>(params_.reserve_points));
}

ErrorCovariance LioFilter::InitialCovariance() const {
  const LioParams& p = params_;
  Eigen::Matrix<double, kErrorStateSize, 1> s;
  s << Eigen::Vector3d::Constant(p.init_sigma_p), Eigen::Vector3d::Constant(p.init_sigma_v),
      Eigen::Vector3d::Constant(p.init_sigma_theta), Eigen::Vector3d::Constant(p.init_sigma_bg),
      Eigen::Vector3d::Constant(p.init_sigma_ba), Eigen::Vector3d::Constant(p.init_sigma_g);
  return s.array().square().matrix().asDiagonal();
}

void LioFilter::InitializeKnownPose(const NominalState& x, const ImuSample& sample) {
  CheckFinite(sample);
  imu_.Reset(x, InitialCovariance(), sample, has_last_ && last_.t < sample.t ? &last_ : nullptr);
  last_ = sample;
  has_last_ = true;
  initialized_ = true;
  map_empty_ = true;
}

void LioFilter::InitializeFromRest() {
  Eigen::Vector3d f = Eigen::Vector3d::Zero(), w = Eigen::Vector3d::Zero();
  for (const ImuSample& s : rest_) f += s.accel, w += s.gyro;
  f /= static_cast<double>(rest_.size());
  w /= static_cast<double>(rest_.size());
  NominalState x;
  x.p_W = params_.rest_position_W;
  x.q_WI = Eigen::Quaterniond::FromTwoVectors(f, Eigen::Vector3d::UnitZ());
  x.b_g = w;
  x.g_W = Eigen::Vector3d(0.0, 0.0, -f.norm());
  const ImuSample* previous = rest_.size() >= 2 ? &rest_[rest_.size() - 2] : nullptr;
  imu_.Reset(x, InitialCovariance(), rest_.back(), previous);
  initialized_ = true;
  map_empty_ = true;
}

bool LioFilter::AddImu(const ImuSample& sample) {
  CheckFinite(sample);
  if (has_last_ && !(sample.t > last_.t)) return false;
  if (initialized_) {
    imu_.Add(sample);
    if (imu_.poses().size() >= kPoseBufferSamples) imu_.DiscardPosesBefore(sample.t - kPoseHistory_s);
  } else if (params_.rest_samples > 0) {
    rest_.push_back(sample);
    if (static_cast<int>(rest_.size()) >= params_.rest_samples) InitializeFromRest();
  }
  last_ = sample;
  has_last_ = true;
  return true;
}

bool LioFilter::CanProcess(const PointCloud& frame) const {
  return initialized_ && frame.frame_index > last_frame_index_ &&
         imu_.time() >= frame.frame_start_time_s + frame.frame_duration_s - 1e-6;
}

int LioFilter::Linearize(const NominalState& x, bool search, Eigen::Matrix<double, 6, 6>* HtH,
                         Eigen::Matrix<double, 6, 1>* Htz, double* sum_z2) {
  HtH->setZero();
  Htz->setZero();
  *sum_z2 = 0.0;
  const Eigen::Matrix3d R = x.q_WI.toRotationMatrix();
  const Eigen::Matrix3d R_IL = params_.X_IL.linear();
  const Eigen::Vector3d t_IL = params_.X_IL.translation();
  const int k = params_.num_neighbors;
  const float max_d = static_cast<float>(params_.max_neighbor_distance_m);
  const float plane_thr = static_cast<float>(params_.plane_threshold_m);
  if (search) {
    planes_.resize(points_L_.size());
    has_plane_.resize(points_L_.size());
  }
  int matched = 0;
  for (size_t i = 0; i < points_L_.size(); ++i) {
    const Eigen::Vector3f& p_L = points_L_[i];
    const Eigen::Vector3d p_I = R_IL * p_L.cast<double>() + t_IL;
    const Eigen::Vector3d p_W = R * p_I + x.p_W;
    if (search) {
      has_plane_[i] = map_.Nearest(p_W.cast<float>(), k, max_d, neighbors_.data()) == k &&
                      FitPlane(neighbors_.data(), k, plane_thr, &planes_[i]);
    }
    if (!has_plane_[i]) continue;
    const Eigen::Vector3d n = planes_[i].normal.cast<double>();
    const double z = n.dot(p_W) + planes_[i].offset;
    if (std::abs(z) > params_.residual_gate_m * std::sqrt(static_cast<double>(p_L.norm()))) continue;
    Eigen::Matrix<double, 6, 1> h;
    h << n, p_I.cross(R.transpose() * n);
    HtH->noalias() += h * h.transpose();
    *Htz += h * z;
    *sum_z2 += z * z;
    ++matched;
  }
  return matched;
}

const LioFrameStats& LioFilter::ProcessFrame(const PointCloud& frame) {
  if (!CanProcess(frame)) {
    std::ostringstream os;
    os << "LioFilter::ProcessFrame: frame " << frame.frame_index << " cannot be processed now ("
       << (!initialized_ ? "not initialized" : frame.frame_index <= last_frame_index_ ? "already processed"
                                                                                      : "the IMU has not reached its end")
       << ")";
    throw std::logic_error(os.str());
  }
  const auto start = std::chrono::steady_clock::now();
  const double t_u = imu_.time();
  const double t_first = frame.frame_start_time_s + (frame.empty() ? 0.0 : frame.points.front().time_offset_s);
  if (imu_.poses().empty() || t_first < imu_.poses().front().t - 1e-6) {
    ++frames_skipped_;
    last_frame_index_ = frame.frame_index;
    stats_ = LioFrameStats{};
    stats_.frame_index = frame.frame_index;
    stats_.time_s = t_u;
    return stats_;
  }
  deskewer_.Deskew(frame, imu_.poses(), t_u, &deskewed_);
  downsampler_.Downsample(deskewed_, &points_L_);
  stats_ = LioFrameStats{};
  stats_.frame_index = frame.frame_index;
  stats_.time_s = t_u;
  stats_.points_in = frame.size();
  stats_.points_downsampled = static_cast<int>(points_L_.size());

  NominalState x = imu_.state();
  if (!map_empty_) {
    const NominalState x_pred = x;
    const ErrorCovariance& P = imu_.covariance();
    Eigen::Matrix<double, 6, 6> HtH;
    Eigen::Matrix<double, 6, 1> Htz;
    double sum_z2 = 0.0;
    ErrorCovariance M;
    const double w = 1.0 / (params_.point_sigma_m * params_.point_sigma_m);
    constexpr int kBlock[2] = {kP, kTheta};
    bool have_step = false, search = true;
    for (int it = 0; it < params_.max_iterations; ++it) {
      const int m = Linearize(x, search, &HtH, &Htz, &sum_z2);
      stats_.points_matched = m;
      if (m < params_.min_matched_points) break;
      ErrorCovariance S = ErrorCovariance::Zero();
      ErrorVector g = ErrorVector::Zero();
      for (int a = 0; a < 2; ++a) {
        g.segment<3>(kBlock[a]) = w * Htz.segment<3>(3 * a);
        for (int b = 0; b < 2; ++b) S.block<3, 3>(kBlock[a], kBlock[b]) = w * HtH.block<3, 3>(3 * a, 3 * b);
      }
      M = ErrorCovariance::Identity() + P * S;
      const Eigen::PartialPivLU<ErrorCovariance> lu(M);
      const ErrorVector delta = -lu.solve(P * g + BoxMinus(x, x_pred));
      x = BoxPlus(x, delta);
      have_step = true;
      stats_.iterations = it + 1;
      stats_.residual_rms_m = std::sqrt(sum_z2 / m);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(HtH.block<3, 3>(0, 0) / m, Eigen::EigenvaluesOnly);
      stats_.degeneracy = eig.eigenvalues()[0];
      const double step = std::max(delta.segment<3>(kP).norm(), delta.segment<3>(kTheta).norm());
      if (step < params_.convergence_eps) break;
      search = step > params_.research_step_m;
    }
    if (have_step) {
      ErrorCovariance P_new = M.partialPivLu().solve(P);
      P_new = 0.5 * (P_new + P_new.transpose()).eval();
      imu_.SetState(x, P_new);
      stats_.updated = true;
    } else {
      x = x_pred;
    }
  }
  // Map the frame at the (updated) pose.
  const Eigen::Isometry3d X_WI = Eigen::Translation3d(x.p_W) * x.q_WI;
  const Eigen::Isometry3d X_WL = X_WI * params_.X_IL;
  last_X_WL_ = X_WL;
  last_mapped_index_ = frame.frame_index;
  last_mapped_time_s_ = t_u;
  points_W_.clear();
  for (const Eigen::Vector3f& p_L : points_L_) points_W_.push_back((X_WL * p_L.cast<double>()).cast<float>());
  map_.Insert(points_W_.data(), static_cast<int>(points_W_.size()));
  map_empty_ = map_.size() == 0;
  if (frames_processed_ % 10 == 9) map_.RemoveOutside(x.p_W, params_.map_radius_m);
  // The next frame starts where this one ended: keep the poses from there on.
  imu_.DiscardPosesBefore(frame.frame_start_time_s + frame.frame_duration_s);
  last_frame_index_ = frame.frame_index;
  ++frames_processed_;
  stats_.map_points = map_.size();
  stats_.map_bytes = map_.memory_bytes();
  stats_.wall_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
  return stats_;
}

}  // namespace spinner::systems::estimators
