#include "spinner/systems/planning/local_trajectory.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>

namespace spinner::systems::planning {

using optimization::Minco;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSplitStretch = 1.25;  // a split piece's two halves take this much longer in all

[[noreturn]] void Bad(const std::string& field, const std::string& rule, double value) {
  std::ostringstream os;
  os << "LocalTrajectoryParams: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(os.str());
}

void RequirePositive(const char* field, double v) {
  if (!(v > 0) || !std::isfinite(v)) Bad(field, "> 0 and finite", v);
}

}  // namespace

void LocalTrajectoryParams::Validate() const {
  if (order != 3 && order != 4) Bad("order", "3 or 4", order);
  RequirePositive("cruise_velocity_m_s", cruise_velocity_m_s);
  if (!(max_velocity_m_s >= cruise_velocity_m_s) || !std::isfinite(max_velocity_m_s)) {
    Bad("max_velocity_m_s", ">= cruise_velocity_m_s (" + std::to_string(cruise_velocity_m_s) + ")",
        max_velocity_m_s);
  }
  RequirePositive("max_acceleration_m_s2", max_acceleration_m_s2);
  if (!(max_tilt_deg > 0 && max_tilt_deg <= 80)) Bad("max_tilt_deg", "in (0, 80]", max_tilt_deg);
  RequirePositive("gravity_m_s2", gravity_m_s2);
  if (!(max_thrust_acceleration_m_s2 == 0.0 || max_thrust_acceleration_m_s2 > gravity_m_s2) ||
      !std::isfinite(max_thrust_acceleration_m_s2)) {
    Bad("max_thrust_acceleration_m_s2", "0 (no limit) or above gravity_m_s2 (" + std::to_string(gravity_m_s2) + ")",
        max_thrust_acceleration_m_s2);
  }
  RequirePositive("waypoint_spacing_m", waypoint_spacing_m);
  RequirePositive("min_piece_duration_s", min_piece_duration_s);
  RequirePositive("check_step_m", check_step_m);
  if (!(start_escape_radius_m >= 0) || !std::isfinite(start_escape_radius_m)) {
    Bad("start_escape_radius_m", ">= 0 and finite", start_escape_radius_m);
  }
  RequirePositive("collision_weight", collision_weight);
  if (max_rounds < 1) Bad("max_rounds", ">= 1", max_rounds);
  if (max_waypoints < 1) Bad("max_waypoints", ">= 1", max_waypoints);
}

LocalTrajectoryOptimizer::LocalTrajectoryOptimizer(const LocalTrajectoryParams& params)
    : params_(params), minco_(params.order == 3 ? 3 : 4), basis_(params.order == 3 ? 3 : 4) {
  params_.Validate();
}

const char* LocalTrajectoryOptimizer::StatusName(Status status) {
  switch (status) {
    case Status::kOk: return "ok";
    case Status::kCollision: return "collision";
    case Status::kLimits: return "limits";
  }
  return "?";
}

void LocalTrajectoryOptimizer::Solve(const Eigen::Ref<const Eigen::Matrix3Xd>& head) {
  const int m = static_cast<int>(pieces_.size());
  if (minco_.num_pieces() != m) minco_.Reset(m);
  minco_.Generate(head, tail_, waypoints_, durations_);
}

Eigen::Vector3d LocalTrajectoryOptimizer::NearestOnGuide(const std::vector<Eigen::Vector3d>& guide,
                                                         const Piece& piece, const Eigen::Vector3d& p) const {
  Eigen::Vector3d best = guide[piece.guide_begin];
  double best2 = (p - best).squaredNorm();
  for (int i = piece.guide_begin; i < piece.guide_end; ++i) {
    const Eigen::Vector3d a = guide[i], d = guide[i + 1] - guide[i];
    const double len2 = d.squaredNorm();
    const double u = len2 > 0 ? std::clamp((p - a).dot(d) / len2, 0.0, 1.0) : 0.0;
    const Eigen::Vector3d q = a + u * d;
    const double d2 = (p - q).squaredNorm();
    if (d2 < best2) {
      best2 = d2;
      best = q;
    }
  }
  return best;
}

void LocalTrajectoryOptimizer::FitWaypoints(const Eigen::Ref<const Eigen::Matrix3Xd>& head) {
  const int m = static_cast<int>(pieces_.size()), n = m - 1, s = params_.order;
  if (n <= 0 || attractors_.empty()) return;
  std::vector<double> starts(static_cast<std::size_t>(m), 0.0);
  for (int i = 1; i < m; ++i) starts[i] = starts[i - 1] + durations_[i - 1];
  const int c = static_cast<int>(attractors_.size());
  Eigen::VectorXd times(c);
  for (int k = 0; k < c; ++k) {
    const Attractor& a = attractors_[k];
    times[k] = starts[a.piece] + a.tau * durations_[a.piece];
  }
  if (basis_.num_pieces() != m) basis_.Reset(m);
  // b(t): the actual head and tail, zero waypoints.
  Eigen::Matrix3Xd zero_wp = Eigen::Matrix3Xd::Zero(3, n);
  basis_.Generate(head, tail_, zero_wp, durations_);
  Eigen::MatrixXd residual(c, 3);  // g_c - b(t_c)
  for (int k = 0; k < c; ++k) residual.row(k) = (attractors_[k].target - basis_.Eval(times[k], 0)).transpose();
  // phi_j(t_c): the unit response of waypoint j.
  const Eigen::Matrix3Xd zero_end = Eigen::Matrix3Xd::Zero(3, s);
  Eigen::MatrixXd phi(c, n);
  for (int j = 0; j < n; ++j) {
    zero_wp.setZero();
    zero_wp.col(j).setOnes();
    basis_.Generate(zero_end, zero_end, zero_wp, durations_);
    for (int k = 0; k < c; ++k) phi(k, j) = basis_.Eval(times[k], 0).x();
  }
  const double w = params_.collision_weight;
  Eigen::MatrixXd normal = w * phi.transpose() * phi;
  normal.diagonal().array() += 1.0;
  const Eigen::MatrixXd rhs = waypoints_.transpose() + w * phi.transpose() * residual;
  waypoints_ = normal.ldlt().solve(rhs).transpose();
}

LocalTrajectoryOptimizer::Result LocalTrajectoryOptimizer::Optimize(const mapping::OccupancyMap& map,
                                                                    const Eigen::Ref<const Eigen::Matrix3Xd>& head,
                                                                    const std::vector<Eigen::Vector3d>& guide,
                                                                    const std::vector<int>& kept) {
  const int s = params_.order;
  if (head.cols() != s || !head.allFinite()) {
    throw std::invalid_argument("LocalTrajectoryOptimizer: head must be 3 x " + std::to_string(s) +
                                " and finite, got 3 x " + std::to_string(head.cols()));
  }
  if (guide.size() < 2) throw std::invalid_argument("LocalTrajectoryOptimizer: guide needs >= 2 points");
  if (kept.size() < 2 || kept.front() != 0 || kept.back() != static_cast<int>(guide.size()) - 1) {
    throw std::invalid_argument("LocalTrajectoryOptimizer: kept must run from 0 to guide.size() - 1");
  }
  for (std::size_t i = 1; i < kept.size(); ++i) {
    if (kept[i] <= kept[i - 1]) throw std::invalid_argument("LocalTrajectoryOptimizer: kept must increase");
  }
  for (const Eigen::Vector3d& p : guide) {
    if (!p.allFinite()) throw std::invalid_argument("LocalTrajectoryOptimizer: guide has a non-finite point");
  }
  const Eigen::Vector3d start = guide.front(), goal = guide.back();
  // Waypoints: the shortcut's points, long segments split.
  double total = 0;
  for (std::size_t i = 1; i < kept.size(); ++i) total += (guide[kept[i]] - guide[kept[i - 1]]).norm();
  const double spacing = std::max(params_.waypoint_spacing_m, total / params_.max_waypoints);
  pieces_.clear();
  std::vector<Eigen::Vector3d> points;
  for (std::size_t i = 1; i < kept.size(); ++i) {
    const Eigen::Vector3d a = guide[kept[i - 1]], b = guide[kept[i]];
    const int parts = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing - 1e-9)));
    for (int k = 1; k <= parts; ++k) {
      points.push_back(a + (b - a) * (static_cast<double>(k) / parts));
      pieces_.push_back({kept[i - 1], kept[i]});
    }
  }
  const int m0 = static_cast<int>(pieces_.size());
  waypoints_.resize(3, m0 - 1);
  for (int i = 0; i + 1 < m0; ++i) waypoints_.col(i) = points[i];
  // Times.
  const double vc = params_.cruise_velocity_m_s, amax = params_.max_acceleration_m_s2;
  durations_.resize(m0);
  Eigen::Vector3d prev = start;
  for (int i = 0; i < m0; ++i) {
    const double len = (points[i] - prev).norm();
    durations_[i] = std::max(len / vc, params_.min_piece_duration_s);
    if (i == 0) {
      const Eigen::Vector3d dir = len > 0 ? Eigen::Vector3d((points[0] - start) / len) : Eigen::Vector3d::Zero();
      durations_[i] += std::max(0.0, vc - head.col(1).dot(dir)) / amax;
    }
    prev = points[i];
  }
  durations_[m0 - 1] += vc / amax;
  tail_ = Eigen::Matrix3Xd::Zero(3, s);
  tail_.col(0) = goal;
  attractors_.clear();
  collided_.assign(static_cast<std::size_t>(m0), 0);

  const double escape2 = params_.start_escape_radius_m * params_.start_escape_radius_m;
  const double dt = params_.check_step_m / params_.max_velocity_m_s;
  const double max_tilt = params_.max_tilt_deg * kPi / 180.0, g = params_.gravity_m_s2;
  Result result;
  struct Hit {
    int piece;
    double tau;
    Eigen::Vector3d p;
  };
  std::vector<Hit> hits;
  for (int round = 0; round < params_.max_rounds; ++round) {
    result.rounds = round + 1;
    Solve(head);
    const int m = static_cast<int>(pieces_.size());
    hits.clear();
    double vmax = 0, amax_seen = 0, tilt_max = 0, thrust_max = 0;
    double piece_start = 0;
    for (int i = 0; i < m; ++i) {
      const double T = durations_[i];
      const int steps = std::max(1, static_cast<int>(std::ceil(T / dt)));
      for (int k = (i == 0 ? 0 : 1); k <= steps; ++k) {
        const double tau = static_cast<double>(k) / steps;
        const optimization::MincoSample x = minco_.EvalSample(piece_start + tau * T);
        if ((x.position - start).squaredNorm() > escape2 && map.IsOccupiedInflated(x.position)) {
          hits.push_back({i, tau, x.position});
        }
        vmax = std::max(vmax, x.velocity.norm());
        amax_seen = std::max(amax_seen, x.acceleration.norm());
        const double az = g + x.acceleration.z();
        tilt_max = std::max(tilt_max, std::atan2(x.acceleration.head<2>().norm(), std::max(az, 1e-9)));
        thrust_max = std::max(thrust_max, std::hypot(x.acceleration.head<2>().norm(), az));
      }
      piece_start += T;
    }
    result.max_speed_m_s = vmax;
    result.max_acceleration_m_s2 = amax_seen;
    result.max_tilt_deg = tilt_max * 180.0 / kPi;
    result.max_thrust_acceleration_m_s2 = thrust_max;
    result.waypoints = m - 1;
    result.duration_s = minco_.total_duration();
    if (hits.empty()) {
      const double f_max = params_.max_thrust_acceleration_m_s2;
      const double k_thrust = f_max > 0.0 ? std::sqrt(std::max(0.0, thrust_max - g) / (f_max - g)) : 0.0;
      const double k = std::max({vmax / params_.max_velocity_m_s, std::sqrt(amax_seen / params_.max_acceleration_m_s2),
                                 std::sqrt(tilt_max / max_tilt), k_thrust});
      if (k <= 1.0) {
        result.status = Status::kOk;
        return result;
      }
      result.status = Status::kLimits;
      durations_ *= std::clamp(k, 1.05, 2.0);
      continue;
    }
    result.status = Status::kCollision;
    // Split the pieces that collided before (or a single piece, which has no waypoint to move).
    bool split = false;
    for (int i = m - 1; i >= 0; --i) {
      if (static_cast<int>(pieces_.size()) >= params_.max_waypoints + 1) break;
      if (collided_[i] == 0 && m > 1) continue;
      // The piece's colliding samples: split at the middle one's attractor.
      int first = -1, last = -1;
      for (int h = 0; h < static_cast<int>(hits.size()); ++h) {
        if (hits[h].piece != i) continue;
        if (first < 0) first = h;
        last = h;
      }
      if (first < 0) continue;
      const Hit& mid = hits[(first + last) / 2];
      const Piece piece = pieces_[i];
      const Eigen::Vector3d target = NearestOnGuide(guide, piece, mid.p);
      // The guide vertex nearest the target divides the guide between the two halves.
      int gv = piece.guide_begin;
      double best = 1e300;
      for (int v = piece.guide_begin; v <= piece.guide_end; ++v) {
        const double d = (guide[v] - target).squaredNorm();
        if (d < best) best = d, gv = v;
      }
      const double T = durations_[i];
      pieces_[i] = {piece.guide_begin, gv};
      pieces_.insert(pieces_.begin() + i + 1, Piece{gv, piece.guide_end});
      Eigen::Matrix3Xd wp(3, waypoints_.cols() + 1);
      wp.leftCols(i) = waypoints_.leftCols(i);
      wp.col(i) = target;
      wp.rightCols(waypoints_.cols() - i) = waypoints_.rightCols(waypoints_.cols() - i);
      waypoints_ = wp;
      Eigen::VectorXd d(durations_.size() + 1);
      d.head(i) = durations_.head(i);
      // Slower too: where pulling the waypoints did not clear it, the turn is too tight for the time.
      d[i] = std::max(kSplitStretch * mid.tau * T, params_.min_piece_duration_s);
      d[i + 1] = std::max(kSplitStretch * (1 - mid.tau) * T, params_.min_piece_duration_s);
      d.tail(durations_.size() - i - 1) = durations_.tail(durations_.size() - i - 1);
      durations_ = d;
      collided_.insert(collided_.begin() + i + 1, 0);
      collided_[i] = 0;
      split = true;
    }
    if (split) {
      attractors_.clear();  // their pieces moved
      continue;
    }
    for (const Hit& h : hits) {
      attractors_.push_back({h.piece, h.tau, NearestOnGuide(guide, pieces_[h.piece], h.p)});
      collided_[h.piece] = 1;
    }
    FitWaypoints(head);
  }
  return result;
}

Minco MakeBrakingTrajectory(const Eigen::Ref<const Eigen::Matrix3Xd>& head, double brake_m_s2) {
  if (!(brake_m_s2 > 0) || !std::isfinite(brake_m_s2)) {
    throw std::invalid_argument("MakeBrakingTrajectory: brake_m_s2 must be > 0 and finite, got " +
                                std::to_string(brake_m_s2));
  }
  const int s = static_cast<int>(head.cols());
  if ((s != 3 && s != 4) || !head.allFinite()) {
    throw std::invalid_argument("MakeBrakingTrajectory: head must be 3 x 3 or 3 x 4 and finite");
  }
  const Eigen::Vector3d v = head.col(1);
  const double speed = v.norm();
  Eigen::Matrix3Xd tail = Eigen::Matrix3Xd::Zero(3, s);
  Eigen::VectorXd durations(1);
  durations[0] = std::max(1.875 * speed / brake_m_s2, 0.5);
  tail.col(0) = head.col(0) + 0.5 * v * durations[0];
  Minco minco(s, 1);
  minco.Generate(head, tail, Eigen::Matrix3Xd::Zero(3, 0), durations);
  return minco;
}

}  // namespace spinner::systems::planning
