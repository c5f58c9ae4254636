#include "spinner/systems/estimators/plane_fit.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

namespace spinner::systems::estimators {

bool FitPlane(const MapNeighbor* points, int n, float max_point_distance_m, Plane* plane) {
  if (!(max_point_distance_m >= 0.0f) || !std::isfinite(max_point_distance_m)) {
    throw std::invalid_argument("FitPlane: max_point_distance_m must be finite and >= 0, got " +
                                std::to_string(max_point_distance_m));
  }
  if (plane == nullptr) throw std::invalid_argument("FitPlane: plane is null");
  if (n < 3) return false;
  if (points == nullptr) throw std::invalid_argument("FitPlane: points is null with n = " + std::to_string(n));

  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (int i = 0; i < n; ++i) mean += points[i].point.cast<double>();
  mean /= n;
  if (!mean.allFinite()) return false;
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d d = points[i].point.cast<double>() - mean;
    cov.noalias() += d * d.transpose();
  }
  cov /= n;
  // Eigenvalues in closed form (the trigonometric solution of the characteristic cubic):
  //   q = tr(C) / 3,  p = sqrt(tr((C - q I)^2) / 6),  B = (C - q I) / p,
  //   l_j = q + 2 p cos(acos(det(B) / 2) / 3 + 2 pi j / 3),  j = 0 (largest), 1 (smallest), 2.
  const double q = cov.trace() / 3.0;
  const double b00 = cov(0, 0) - q, b11 = cov(1, 1) - q, b22 = cov(2, 2) - q;
  const double c01 = cov(0, 1), c02 = cov(0, 2), c12 = cov(1, 2);
  const double p = std::sqrt((b00 * b00 + b11 * b11 + b22 * b22 + 2.0 * (c01 * c01 + c02 * c02 + c12 * c12)) / 6.0);
  if (!(p > 0.0)) return false;  // isotropic or coincident
  const double det = b00 * (b11 * b22 - c12 * c12) - c01 * (c01 * b22 - c12 * c02) + c02 * (c01 * c12 - b11 * c02);
  const double phi = std::acos(std::clamp(det / (2.0 * p * p * p), -1.0, 1.0)) / 3.0;
  const double l2 = q + 2.0 * p * std::cos(phi), l0 = q + 2.0 * p * std::cos(phi + 2.0 * M_PI / 3.0);
  const double l1 = 3.0 * q - l0 - l2;
  if (!(l1 > 1e-3 * l2) || !(l1 > 1e-8)) return false;  // coincident or collinear
  // The eigenvector of l0: the largest cross product of two rows of C - l0 I (rank 2, l0 simple).
  const Eigen::Vector3d r0(cov(0, 0) - l0, c01, c02), r1(c01, cov(1, 1) - l0, c12), r2(c02, c12, cov(2, 2) - l0);
  const Eigen::Vector3d x01 = r0.cross(r1), x02 = r0.cross(r2), x12 = r1.cross(r2);
  const double n01 = x01.squaredNorm(), n02 = x02.squaredNorm(), n12 = x12.squaredNorm();
  const Eigen::Vector3d& best = n01 >= n02 ? (n01 >= n12 ? x01 : x12) : (n02 >= n12 ? x02 : x12);
  const double best_norm2 = std::max(n01, std::max(n02, n12));
  if (!(best_norm2 > 0.0)) return false;
  const Eigen::Vector3d normal = best / std::sqrt(best_norm2);
  const double offset = -normal.dot(mean);
  for (int i = 0; i < n; ++i) {
    const double distance = std::abs(normal.dot(points[i].point.cast<double>()) + offset);
    if (!(distance <= max_point_distance_m)) return false;
  }
  plane->normal = normal.cast<float>();
  plane->offset = static_cast<float>(offset);
  return true;
}

}  // namespace spinner::systems::estimators
