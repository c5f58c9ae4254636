#pragma once
/// @file
/// SceneClearance: the exact Euclidean distance from a point to the nearest triangle of a
/// physics::Scene -- how close a flight came to the garage's pillars or the forest's trees.
///
/// Construction (once, O(T + cells)): every triangle (vertices kept in single precision as
/// in the scene, with its axis-aligned box) is binned into each cell of a uniform 3-D grid
/// over the scene's bounds that its box overlaps (cells of 2 m, enlarged if the grid would
/// exceed ~2M cells; compressed-row storage).
///
/// Query Distance(p, d_max), O(triangles near p):
/// @code
///   best = d_max
///   for r = 0, 1, ...:                       // Chebyshev rings of cells around p's cell
///     if (r - 1) h + (distance from p to its own cell's faces) >= best: stop
///     for each cell of ring r inside the grid, nearer than best:
///       for each triangle of the cell whose box is nearer than best:
///         best = min(best, |p - ClosestPointOnTriangle(p, triangle)|)   // Ericson 5.1.5
///   return best
/// @endcode
/// Every triangle within d_max of p has its box within d_max, overlaps a cell within d_max,
/// and lies in a ring that is visited, so the answer is exact (double precision on the
/// scene's float vertices); a triangle in several cells is merely tested more than once.
/// The grid takes the place of a separate per-mesh box pass: it culls by location, whatever
/// mesh a triangle belongs to. Queries are const and thread-safe (no scratch state).

#include <memory>

#include <Eigen/Core>

#include "spinner/physics/scene.h"

namespace spinner::examples {

class SceneClearance {
 public:
  /// Keeps a reference to `scene` (which must outlive this). Throws std::invalid_argument if
  /// the scene is not committed.
  explicit SceneClearance(const physics::Scene& scene);
  ~SceneClearance();
  SceneClearance(SceneClearance&&) noexcept;
  SceneClearance& operator=(SceneClearance&&) noexcept;

  /// Distance (m) from p_W to the nearest triangle, or max_distance_m if none is nearer.
  /// Throws std::invalid_argument if p_W is not finite or max_distance_m is negative or NaN
  /// (+infinity is allowed: the search then covers the whole scene).
  double Distance(const Eigen::Vector3d& p_W, double max_distance_m = 5.0) const;
  /// The same, and the index of the nearest triangle's mesh in the scene (-1 if none is nearer
  /// than max_distance_m).
  double Distance(const Eigen::Vector3d& p_W, double max_distance_m, int* mesh) const;

  const physics::Scene& scene() const;
  double grid_cell_m() const;
  /// The grid's cells in x, y, z.
  Eigen::Vector3i grid_size() const;

 private:
  struct Impl;
  std::unique_ptr<const Impl> impl_;
};

/// The closest point to p on the triangle (a, b, c) (Ericson, Real-Time Collision Detection,
/// 5.1.5: Voronoi regions of the vertices, then of the edges, else the face). A degenerate
/// triangle (|ab x ac|^2 <= 1e-12 |ab|^2 |ac|^2, i.e. thinner than 1e-6 of its edges) is
/// taken as its three edges, where the region tests would be decided by rounding.
Eigen::Vector3d ClosestPointOnTriangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                       const Eigen::Vector3d& c);

}  // namespace spinner::examples
