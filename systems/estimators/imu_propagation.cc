#include "spinner/systems/estimators/imu_propagation.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace spinner::systems::estimators {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

void CheckSample(const ImuSample& s, const char* which) {
  const auto fail = [&](const char* field) {
    std::ostringstream os;
    os << "Propagate: " << which << " sample's " << field << " is not finite (t = " << s.t << ")";
    throw std::invalid_argument(os.str());
  };
  if (!std::isfinite(s.t)) fail("t");
  if (!s.gyro.allFinite()) fail("gyro");
  if (!s.accel.allFinite()) fail("accel");
}

}  // namespace

Matrix3d Skew(const Vector3d& u) {
  Matrix3d m;
  m << 0.0, -u.z(), u.y(), u.z(), 0.0, -u.x(), -u.y(), u.x(), 0.0;
  return m;
}

Eigen::Quaterniond ExpQuaternion(const Vector3d& phi) {
  const double theta = phi.norm();
  const double half = 0.5 * theta;
  // sin(half) / theta, by its series below 1e-4 rad (error < 1e-17).
  const double k = theta < 1e-4 ? 0.5 - theta * theta / 48.0 : std::sin(half) / theta;
  return Eigen::Quaterniond(std::cos(half), k * phi.x(), k * phi.y(), k * phi.z());
}

Matrix3d ExpMatrix(const Vector3d& phi) { return ExpQuaternion(phi).toRotationMatrix(); }

Vector3d LogQuaternion(const Eigen::Quaterniond& q_in) {
  Eigen::Quaterniond q = q_in.normalized();
  if (q.w() < 0.0) q.coeffs() = -q.coeffs();
  const Vector3d v = q.vec();
  const double s = v.norm();
  // theta = 2 atan2(s, w); theta / s by its series for small s.
  const double k = s < 1e-8 ? 2.0 / q.w() : 2.0 * std::atan2(s, q.w()) / s;
  return k * v;
}

Matrix3d RightJacobian(const Vector3d& phi) {
  const double theta = phi.norm();
  const Matrix3d K = Skew(phi);
  if (theta < 1e-5) return Matrix3d::Identity() - 0.5 * K + K * K / 6.0;
  const double t2 = theta * theta;
  return Matrix3d::Identity() - (1.0 - std::cos(theta)) / t2 * K + (theta - std::sin(theta)) / (t2 * theta) * K * K;
}

NominalState BoxPlus(const NominalState& x, const ErrorVector& dx) {
  NominalState y = x;
  y.p_W += dx.segment<3>(kP);
  y.v_W += dx.segment<3>(kV);
  y.q_WI = (x.q_WI * ExpQuaternion(dx.segment<3>(kTheta))).normalized();
  y.b_g += dx.segment<3>(kBg);
  y.b_a += dx.segment<3>(kBa);
  y.g_W += dx.segment<3>(kG);
  return y;
}

ErrorVector BoxMinus(const NominalState& y, const NominalState& x) {
  ErrorVector dx;
  dx.segment<3>(kP) = y.p_W - x.p_W;
  dx.segment<3>(kV) = y.v_W - x.v_W;
  dx.segment<3>(kTheta) = LogQuaternion(x.q_WI.conjugate() * y.q_WI);
  dx.segment<3>(kBg) = y.b_g - x.b_g;
  dx.segment<3>(kBa) = y.b_a - x.b_a;
  dx.segment<3>(kG) = y.g_W - x.g_W;
  return dx;
}

NominalState Propagate(const NominalState& x, const ImuSample* previous, const ImuSample& current,
                       const ImuSample& next, PropagationJacobians* jacobians) {
  CheckSample(current, "current");
  CheckSample(next, "next");
  if (previous != nullptr) CheckSample(*previous, "previous");
  const double h = next.t - current.t;
  if (!(h > 0.0)) {
    std::ostringstream os;
    os << "Propagate: dt must be positive, got " << h << " (from t = " << current.t << " to " << next.t << ")";
    throw std::invalid_argument(os.str());
  }
  double hm = 0.0;
  if (previous != nullptr) {
    hm = current.t - previous->t;
    if (!(hm > 0.0)) {
      std::ostringstream os;
      os << "Propagate: previous dt must be positive, got " << hm;
      throw std::invalid_argument(os.str());
    }
  }

  // Weights of the samples k-1, k, k+1 (file comment).
  double c[3], d[3];
  if (previous != nullptr) {
    const double r = hm / h;
    c[0] = -1.0 / (6.0 * r * (r + 1.0));
    c[1] = (1.0 + 3.0 * r) / (6.0 * r);
    c[2] = (2.0 + 3.0 * r) / (6.0 * (1.0 + r));
    d[0] = -1.0 / (12.0 * r * (r + 1.0));
    d[1] = (1.0 + 4.0 * r) / (12.0 * r);
    d[2] = (1.0 + 2.0 * r) / (12.0 * (1.0 + r));
  } else {
    c[0] = 0.0, c[1] = 0.5, c[2] = 0.5;
    d[0] = 0.0, d[1] = 1.0 / 3.0, d[2] = 1.0 / 6.0;
  }

  Vector3d w[3], f[3];
  w[1] = current.gyro - x.b_g;
  w[2] = next.gyro - x.b_g;
  f[1] = current.accel - x.b_a;
  f[2] = next.accel - x.b_a;
  if (previous != nullptr) {
    w[0] = previous->gyro - x.b_g;
    f[0] = previous->accel - x.b_a;
  } else {
    w[0].setZero();
    f[0].setZero();
  }

  const Vector3d omega = h * (c[0] * w[0] + c[1] * w[1] + c[2] * w[2]) + (h * h / 12.0) * w[1].cross(w[2]);
  const Vector3d psi = previous != nullptr ? Vector3d(-0.5 * hm * (w[0] + w[1])) : Vector3d::Zero();
  const Matrix3d R = x.q_WI.normalized().toRotationMatrix();
  Matrix3d E[3];
  E[0] = ExpMatrix(psi);
  E[1].setIdentity();
  E[2] = ExpMatrix(omega);
  Vector3d u[3], a[3];
  Vector3d sum_c = Vector3d::Zero(), sum_d = Vector3d::Zero();
  for (int j = 0; j < 3; ++j) {
    u[j] = E[j] * f[j];
    a[j] = R * u[j] + x.g_W;
    sum_c += c[j] * a[j];
    sum_d += d[j] * a[j];
  }

  NominalState y = x;
  y.p_W = x.p_W + h * x.v_W + h * h * sum_d;
  y.v_W = x.v_W + h * sum_c;
  y.q_WI = (x.q_WI * ExpQuaternion(omega)).normalized();

  if (jacobians != nullptr) {
    ErrorCovariance& F = jacobians->F_x;
    F.setIdentity();
    const Matrix3d dOmega_dbg = -h * Matrix3d::Identity() + (h * h / 12.0) * (Skew(w[2]) - Skew(w[1]));
    const Matrix3d Jr = RightJacobian(omega);
    Matrix3d da_dtheta[3], da_dba[3], da_dbg[3];
    for (int j = 0; j < 3; ++j) {
      da_dtheta[j] = -R * Skew(u[j]);
      da_dba[j] = -R * E[j];
    }
    da_dbg[1].setZero();
    da_dbg[2] = -R * E[2] * Skew(f[2]) * Jr * dOmega_dbg;
    da_dbg[0] = previous != nullptr ? Matrix3d(-R * E[0] * Skew(f[0]) * RightJacobian(psi) * hm) : Matrix3d::Zero();
    Matrix3d sc_theta = Matrix3d::Zero(), sd_theta = Matrix3d::Zero(), sc_bg = Matrix3d::Zero(),
             sd_bg = Matrix3d::Zero(), sc_ba = Matrix3d::Zero(), sd_ba = Matrix3d::Zero();
    for (int j = 0; j < 3; ++j) {
      sc_theta += c[j] * da_dtheta[j];
      sd_theta += d[j] * da_dtheta[j];
      sc_bg += c[j] * da_dbg[j];
      sd_bg += d[j] * da_dbg[j];
      sc_ba += c[j] * da_dba[j];
      sd_ba += d[j] * da_dba[j];
    }
    const double sum_cw = c[0] + c[1] + c[2], sum_dw = d[0] + d[1] + d[2];  // 1 and 1/2
    F.block<3, 3>(kP, kV) = h * Matrix3d::Identity();
    F.block<3, 3>(kP, kTheta) = h * h * sd_theta;
    F.block<3, 3>(kP, kBg) = h * h * sd_bg;
    F.block<3, 3>(kP, kBa) = h * h * sd_ba;
    F.block<3, 3>(kP, kG) = h * h * sum_dw * Matrix3d::Identity();
    F.block<3, 3>(kV, kTheta) = h * sc_theta;
    F.block<3, 3>(kV, kBg) = h * sc_bg;
    F.block<3, 3>(kV, kBa) = h * sc_ba;
    F.block<3, 3>(kV, kG) = h * sum_cw * Matrix3d::Identity();
    F.block<3, 3>(kTheta, kTheta) = E[2].transpose();
    F.block<3, 3>(kTheta, kBg) = Jr * dOmega_dbg;

    NoiseJacobian& G = jacobians->F_w;
    G.setZero();
    G.block<9, 3>(0, 0) = F.block<9, 3>(0, kBg);  // n_g enters as b_g does (p, v, theta rows)
    G.block<9, 3>(0, 3) = F.block<9, 3>(0, kBa);  // n_a as b_a
    G.block<3, 3>(kBg, 6).setIdentity();
    G.block<3, 3>(kBa, 9).setIdentity();
  }
  return y;
}

NoiseCovariance DiscreteNoiseCovariance(const ImuNoiseDensities& n, double dt) {
  const auto check = [](double value, const char* name) {
    if (!(value >= 0.0) || !std::isfinite(value)) {
      throw std::invalid_argument(std::string("DiscreteNoiseCovariance: ") + name +
                                  " must be finite and >= 0, got " + std::to_string(value));
    }
  };
  check(n.gyro_noise, "gyro_noise");
  check(n.accel_noise, "accel_noise");
  check(n.gyro_bias_walk, "gyro_bias_walk");
  check(n.accel_bias_walk, "accel_bias_walk");
  if (!(dt > 0.0) || !std::isfinite(dt)) {
    throw std::invalid_argument("DiscreteNoiseCovariance: dt must be positive, got " + std::to_string(dt));
  }
  NoiseCovariance Q = NoiseCovariance::Zero();
  Q.diagonal().segment<3>(0).setConstant(n.gyro_noise * n.gyro_noise / dt);
  Q.diagonal().segment<3>(3).setConstant(n.accel_noise * n.accel_noise / dt);
  Q.diagonal().segment<3>(6).setConstant(n.gyro_bias_walk * n.gyro_bias_walk * dt);
  Q.diagonal().segment<3>(9).setConstant(n.accel_bias_walk * n.accel_bias_walk * dt);
  return Q;
}

void PropagateCovariance(const PropagationJacobians& j, const NoiseCovariance& Q, ErrorCovariance* P) {
  const ErrorCovariance FP = j.F_x * (*P);
  P->noalias() = FP * j.F_x.transpose();
  const NoiseJacobian GQ = j.F_w * Q;
  P->noalias() += GQ * j.F_w.transpose();
  *P = 0.5 * (*P + P->transpose()).eval();
}

ImuPose InterpolatePose(const ImuPose& a, const ImuPose& b, double t) {
  const double span = b.t - a.t;
  const double s = span > 0.0 ? std::clamp((t - a.t) / span, 0.0, 1.0) : 0.0;
  ImuPose out;
  out.t = t;
  out.q_WI = a.q_WI.slerp(s, b.q_WI);
  out.p_W = (1.0 - s) * a.p_W + s * b.p_W;
  out.v_W = (1.0 - s) * a.v_W + s * b.v_W;
  return out;
}

ImuIntegrator::ImuIntegrator(int reserve_samples, const ImuNoiseDensities& noise) : noise_(noise) {
  if (reserve_samples < 2) {
    throw std::invalid_argument("ImuIntegrator: reserve_samples must be >= 2, got " + std::to_string(reserve_samples));
  }
  DiscreteNoiseCovariance(noise_, 1.0);  // validates the densities
  poses_.reserve(static_cast<size_t>(reserve_samples));
}

void ImuIntegrator::Reset(const NominalState& x, const ErrorCovariance& P, const ImuSample& sample,
                          const ImuSample* previous) {
  CheckSample(sample, "current");
  if (previous != nullptr) {
    CheckSample(*previous, "previous");
    if (!(previous->t < sample.t)) throw std::invalid_argument("ImuIntegrator::Reset: previous dt must be positive");
  }
  x_ = x;
  P_ = P;
  current_ = sample;
  has_previous_ = previous != nullptr;
  if (has_previous_) previous_ = *previous;
  started_ = true;
  poses_.clear();
  poses_.push_back(ImuPose{sample.t, x.q_WI, x.p_W, x.v_W});
}

void ImuIntegrator::Add(const ImuSample& sample) {
  if (!started_) throw std::logic_error("ImuIntegrator::Add: call Reset first");
  PropagationJacobians jac;
  const NominalState y = Propagate(x_, has_previous_ ? &previous_ : nullptr, current_, sample, &jac);
  PropagateCovariance(jac, DiscreteNoiseCovariance(noise_, sample.t - current_.t), &P_);
  x_ = y;
  previous_ = current_;
  current_ = sample;
  has_previous_ = true;
  poses_.push_back(ImuPose{sample.t, x_.q_WI, x_.p_W, x_.v_W});
}

void ImuIntegrator::BeginFrame() {
  if (poses_.size() > 1) poses_.erase(poses_.begin(), poses_.end() - 1);
}

void ImuIntegrator::DiscardPosesBefore(double t) {
  auto it = std::upper_bound(poses_.begin(), poses_.end(), t, [](double v, const ImuPose& p) { return v < p.t; });
  if (it == poses_.begin()) return;  // every pose is after t: keep them all
  --it;                              // the last pose at or before t
  poses_.erase(poses_.begin(), it);
}

void ImuIntegrator::SetState(const NominalState& x, const ErrorCovariance& P) {
  // X' = C X at the current pose: C = (R' R^T, p' - R' R^T p).
  const Eigen::Quaterniond q_c = (x.q_WI * x_.q_WI.conjugate()).normalized();
  const Eigen::Vector3d p_c = x.p_W - q_c * x_.p_W;
  const Eigen::Vector3d dv = x.v_W - q_c * x_.v_W;
  for (ImuPose& pose : poses_) {
    pose.q_WI = (q_c * pose.q_WI).normalized();
    pose.p_W = q_c * pose.p_W + p_c;
    pose.v_W = q_c * pose.v_W + dv;
  }
  x_ = x;
  P_ = P;
  if (!poses_.empty()) poses_.back() = ImuPose{poses_.back().t, x.q_WI, x.p_W, x.v_W};
}

ImuPose ImuIntegrator::PoseAt(double t) const {
  if (poses_.empty() || t < poses_.front().t || t > poses_.back().t) {
    std::ostringstream os;
    os << "ImuIntegrator::PoseAt: t = " << t << " is outside the recorded poses";
    if (!poses_.empty()) os << " [" << poses_.front().t << ", " << poses_.back().t << "]";
    throw std::out_of_range(os.str());
  }
  if (poses_.size() == 1) return poses_.front();
  auto it = std::upper_bound(poses_.begin(), poses_.end(), t, [](double v, const ImuPose& p) { return v < p.t; });
  if (it == poses_.end()) --it;
  return InterpolatePose(*(it - 1), *it, t);
}

}  // namespace spinner::systems::estimators
