#include "spinner/systems/sensors/lidar_self_returns.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace spinner::systems {
namespace {
constexpr double kInf = std::numeric_limits<double>::infinity();

double IntersectArmSide(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const Eigen::Vector3d& o,
                        const Eigen::Vector3d& d);
}  // namespace

void ValidateLidarSelfReturnParams(const LidarSelfReturnParams& p) {
  const auto fail = [](const std::string& what) {
    throw std::invalid_argument("Lidar: parameter self_returns." + what);
  };
  if (!(std::isfinite(p.rotor_radius_m) && p.rotor_radius_m > 0.0)) {
    fail("rotor_radius_m must be positive, got " + std::to_string(p.rotor_radius_m));
  }
  if (!(std::isfinite(p.arm_radius_m) && p.arm_radius_m > 0.0)) {
    fail("arm_radius_m must be positive, got " + std::to_string(p.arm_radius_m));
  }
  if (!(p.blade_fraction >= 0.0 && p.blade_fraction <= 1.0)) {
    fail("blade_fraction must be in [0, 1], got " + std::to_string(p.blade_fraction));
  }
  if (!(p.reflectivity > 0.0 && p.reflectivity <= 1.0)) {
    fail("reflectivity must be in (0, 1], got " + std::to_string(p.reflectivity));
  }
  if (p.hubs_B_m.size() > 8) fail("hubs_B_m holds at most 8 hubs, got " + std::to_string(p.hubs_B_m.size()));
  for (const Eigen::Vector3d& c : p.hubs_B_m) {
    if (!c.allFinite()) fail("hubs_B_m must be finite");
  }
}

double IntersectSphere(const Eigen::Vector3d& c, double radius, const Eigen::Vector3d& o, const Eigen::Vector3d& d) {
  const Eigen::Vector3d w = o - c;
  const double b = w.dot(d), q = w.squaredNorm() - radius * radius;
  const double disc = b * b - q;
  if (disc < 0.0) return kInf;
  const double sq = std::sqrt(disc);
  if (-b - sq > 0.0) return -b - sq;
  if (-b + sq > 0.0) return -b + sq;
  return kInf;
}

double IntersectArm(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const Eigen::Vector3d& o,
                    const Eigen::Vector3d& d) {
  const double ends = std::min(IntersectSphere(a, radius, o, d), IntersectSphere(b, radius, o, d));
  return std::min(ends, IntersectArmSide(a, b, radius, o, d));
}

namespace {
double IntersectArmSide(const Eigen::Vector3d& a, const Eigen::Vector3d& b, double radius, const Eigen::Vector3d& o,
                        const Eigen::Vector3d& d) {
  const Eigen::Vector3d axis = b - a;
  const double length = axis.norm();
  if (!(length > 0.0)) return kInf;
  const Eigen::Vector3d u = axis / length;
  const Eigen::Vector3d w = o - a;
  // |w_perp + t d_perp|^2 = r^2, the components across the axis.
  const Eigen::Vector3d d_perp = d - d.dot(u) * u, w_perp = w - w.dot(u) * u;
  const double qa = d_perp.squaredNorm(), qb = 2.0 * w_perp.dot(d_perp), qc = w_perp.squaredNorm() - radius * radius;
  if (qa <= 1e-300) return kInf;  // along the axis: only the ends can be hit
  const double disc = qb * qb - 4.0 * qa * qc;
  if (disc < 0.0) return kInf;
  const double sq = std::sqrt(disc);
  for (const double t : {(-qb - sq) / (2.0 * qa), (-qb + sq) / (2.0 * qa)}) {
    if (t <= 0.0) continue;
    const double s = (w + t * d).dot(u);
    if (s >= 0.0 && s <= length) return t;
  }
  return kInf;
}
}  // namespace

double IntersectSelf(const LidarSelfReturnParams& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                     const double* blade_uniforms) {
  double best = kInf;
  for (size_t i = 0; i < p.hubs_B_m.size(); ++i) {
    const Eigen::Vector3d& c = p.hubs_B_m[i];
    best = std::min(best, IntersectArm(Eigen::Vector3d(0.0, 0.0, c.z()), c, p.arm_radius_m, o, d));
    if (d.z() != 0.0 && blade_uniforms[i] < p.blade_fraction) {
      const double t = (c.z() - o.z()) / d.z();
      if (t > 0.0 && t < best && (o + t * d - c).head<2>().squaredNorm() <= p.rotor_radius_m * p.rotor_radius_m) {
        best = t;
      }
    }
  }
  return best;
}

}  // namespace spinner::systems
