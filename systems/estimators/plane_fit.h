#pragma once
/// @file
/// FitPlane: the local plane of a LiDAR point's map neighbours, for the
/// point-to-plane residual of the LiDAR-inertial odometry (FAST-LIO2 eq. 12).
///
/// ## Method: total least squares (the covariance's smallest eigenvector)
/// @code
///   m = mean(p_i),  C = sum (p_i - m)(p_i - m)^T      (double, about the mean)
///   l0 <= l1 <= l2: the eigenvalues of C, in closed form (trigonometric solution of the cubic)
///   normal = v0, the largest cross product of two rows of C - l0 I;  offset = -normal . m
/// @endcode
/// This minimizes the sum of squared orthogonal distances, the quantity the
/// residual uses. FAST-LIO2 instead solves A n = -1 (rows p_i^T) by least
/// squares and normalizes; that is not used here because it cannot represent
/// a plane through the world origin (offset 0 -- the floor under a take-off
/// point at z = 0 is exactly that), is ill-conditioned for planes near it, and
/// minimizes an algebraic error that weights points by their distance from the
/// origin. Centring about the mean makes the fit independent of where the map
/// is (float points 100 m out lose nothing).
///
/// ## Rejections (returns false, *plane untouched)
/// - n < 3;
/// - degenerate: coincident or collinear points, l1 <= 1e-3 l2 or l1 <= (1e-4 m)^2
///   (the second spread under 3 % of the first, or under 0.1 mm): the normal
///   would be arbitrary about the line;
/// - any |normal . p_i + offset| > max_point_distance_m (FAST-LIO2 uses 0.1 m):
///   the neighbours are not one surface (an edge, a corner, an outlier);
/// - any non-finite point.
/// The sign of the normal is not specified. Cost: O(n) plus one acos and two
/// cos (bench_voxel_map times it); no allocation. Tested against
/// Eigen's iterative SelfAdjointEigenSolver.

#include <Eigen/Core>

#include "spinner/systems/estimators/voxel_map.h"

namespace spinner::systems::estimators {

struct Plane {
  Eigen::Vector3f normal;  // unit
  float offset;            // m: normal . p + offset = 0
};

/// Fits a plane to points[0..n) (see the file comment). Throws
/// std::invalid_argument if max_point_distance_m is negative or non-finite, or
/// points or plane is null.
bool FitPlane(const MapNeighbor* points, int n, float max_point_distance_m, Plane* plane);

}  // namespace spinner::systems::estimators
