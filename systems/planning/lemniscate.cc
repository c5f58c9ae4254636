#include "spinner/systems/planning/lemniscate.h"

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace spinner::systems::planning {
namespace {

constexpr double kTwoPi = 6.283185307179586476925286766559;

[[noreturn]] void Invalid(const char* field, const std::string& why, const std::string& value) {
  std::ostringstream os;
  os << "LemniscateParams: " << field << " " << why << ", got " << value;
  throw std::invalid_argument(os.str());
}
std::string Str(double x) {
  std::ostringstream os;
  os << x;
  return os.str();
}
std::string Str(const Eigen::Vector3d& x) {
  std::ostringstream os;
  os << "(" << x.x() << ", " << x.y() << ", " << x.z() << ")";
  return os.str();
}

double PeakPathSpeed(const Eigen::Vector3d& extents) {
  const Eigen::Vector3d h = 0.5 * extents;
  return std::sqrt(h.x() * h.x() + h.z() * h.z() + 4.0 * h.y() * h.y());
}

// The degree-7 smoothstep s and its derivatives, and its integral S (file comment).
struct Smoothstep {
  double S, s, ds, d2s, d3s;
};
Smoothstep EvalSmoothstep(double tau) {
  const double t2 = tau * tau, t3 = t2 * tau, t4 = t3 * tau, t5 = t4 * tau;
  const double u = 1.0 - tau;
  Smoothstep r;
  r.S = t5 * (7.0 + tau * (-14.0 + tau * (10.0 - 2.5 * tau)));
  r.s = t4 * (35.0 + tau * (-84.0 + tau * (70.0 - 20.0 * tau)));
  r.ds = 140.0 * t3 * u * u * u;
  r.d2s = 420.0 * t2 * u * u * (1.0 - 2.0 * tau);
  r.d3s = 840.0 * tau * u * (1.0 + tau * (-5.0 + 5.0 * tau));
  return r;
}

}  // namespace

void ValidateLemniscateParams(const LemniscateParams& p) {
  if (!p.centre_m.allFinite()) Invalid("centre_m", "must be finite", Str(p.centre_m));
  if (!p.extents_m.allFinite() || (p.extents_m.array() < 0.0).any() || !(p.extents_m.maxCoeff() > 0.0))
    Invalid("extents_m", "must be >= 0 with at least one positive", Str(p.extents_m));
  if (!(std::isfinite(p.peak_speed_m_s) && p.peak_speed_m_s > 0.0))
    Invalid("peak_speed_m_s", "must be positive", Str(p.peak_speed_m_s));
  if (p.laps < 1) Invalid("laps", "must be >= 1", std::to_string(p.laps));
  if (!(std::isfinite(p.ramp_time_s) && p.ramp_time_s > 0.0))
    Invalid("ramp_time_s", "must be positive", Str(p.ramp_time_s));
  if (!std::isfinite(p.start_time_s)) Invalid("start_time_s", "must be finite", Str(p.start_time_s));
  const double omega = p.peak_speed_m_s / PeakPathSpeed(p.extents_m);
  const double max_ramp = kTwoPi * p.laps / omega;
  if (p.ramp_time_s > max_ramp)
    Invalid("ramp_time_s", "must be <= laps * lap period = " + Str(max_ramp) + " s (the ramps must fit in the laps)",
            Str(p.ramp_time_s));
}

Lemniscate::Lemniscate(const LemniscateParams& params) : params_(params) {
  ValidateLemniscateParams(params_);
  half_ = 0.5 * params_.extents_m;
  max_dp_dtheta_ = PeakPathSpeed(params_.extents_m);
  omega_ = params_.peak_speed_m_s / max_dp_dtheta_;
  const double tr = params_.ramp_time_s;
  const double total_phase = kTwoPi * params_.laps;
  t1_ = params_.start_time_s + tr;
  t2_ = t1_ + (total_phase - omega_ * tr) / omega_;
  t3_ = t2_ + tr;
  theta2_ = total_phase - 0.5 * omega_ * tr;
}

double Lemniscate::lap_period_s() const { return kTwoPi / omega_; }

Lemniscate::Phase Lemniscate::EvalPhase(double t) const {
  if (std::isnan(t)) throw std::invalid_argument("Lemniscate::Eval: t is NaN");
  const double tr = params_.ramp_time_s, w = omega_;
  Phase ph;
  if (t <= params_.start_time_s) {
    ph.theta = 0.0;
  } else if (t < t1_) {
    const Smoothstep r = EvalSmoothstep((t - params_.start_time_s) / tr);
    ph.theta = w * tr * r.S;
    ph.w1 = w * r.s;
    ph.w2 = w * r.ds / tr;
    ph.w3 = w * r.d2s / (tr * tr);
    ph.w4 = w * r.d3s / (tr * tr * tr);
  } else if (t <= t2_) {
    ph.theta = 0.5 * w * tr + w * (t - t1_);
    ph.w1 = w;
  } else if (t < t3_) {
    const double tau = (t - t2_) / tr;
    const Smoothstep r = EvalSmoothstep(tau);
    ph.theta = theta2_ + w * tr * (tau - r.S);
    ph.w1 = w * (1.0 - r.s);
    ph.w2 = -w * r.ds / tr;
    ph.w3 = -w * r.d2s / (tr * tr);
    ph.w4 = -w * r.d3s / (tr * tr * tr);
  } else {
    ph.theta = kTwoPi * params_.laps;
  }
  return ph;
}

Eigen::Vector3d Lemniscate::PositionAtPhase(double theta) const {
  return params_.centre_m +
         Eigen::Vector3d(half_.x() * std::sin(theta), half_.y() * std::sin(2.0 * theta), half_.z() * std::sin(theta));
}

FlatOutput Lemniscate::Eval(double t) const {
  const Phase ph = EvalPhase(t);
  FlatOutput out;
  if (t <= params_.start_time_s || t >= t3_) {  // held at the centre, at rest (exactly)
    out.position = params_.centre_m;
    return out;
  }
  const double s1 = std::sin(ph.theta), c1 = std::cos(ph.theta);
  const double s2 = std::sin(2.0 * ph.theta), c2 = std::cos(2.0 * ph.theta);
  const double A = half_.x(), B = half_.y(), C = half_.z();
  // P_i = d^i p / dtheta^i.
  const Eigen::Vector3d P1(A * c1, 2.0 * B * c2, C * c1);
  const Eigen::Vector3d P2(-A * s1, -4.0 * B * s2, -C * s1);
  const Eigen::Vector3d P3(-A * c1, -8.0 * B * c2, -C * c1);
  const Eigen::Vector3d P4(A * s1, 16.0 * B * s2, C * s1);
  const double w1 = ph.w1, w2 = ph.w2, w3 = ph.w3, w4 = ph.w4;
  out.position = params_.centre_m + Eigen::Vector3d(A * s1, B * s2, C * s1);
  out.velocity = P1 * w1;
  out.acceleration = P2 * (w1 * w1) + P1 * w2;
  out.jerk = P3 * (w1 * w1 * w1) + P2 * (3.0 * w1 * w2) + P1 * w3;
  out.snap = P4 * (w1 * w1 * w1 * w1) + P3 * (6.0 * w1 * w1 * w2) + P2 * (3.0 * w2 * w2 + 4.0 * w1 * w3) + P1 * w4;
  return out;
}

}  // namespace spinner::systems::planning
