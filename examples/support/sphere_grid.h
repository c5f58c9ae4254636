#pragma once
/// @file
/// EqualAreaSphereGrid: the unit sphere cut into N cells of exactly equal
/// area, for measuring which directions a sensor has seen.
///
/// Leopardi's recursive zonal equal-area partition of S^2 (P. Leopardi, "A
/// partition of the unit sphere into regions of equal area and small
/// diameter", ETNA 25, 2006): two polar caps of one cell each, and collars
/// of latitude between them, collar i holding m_i cells split evenly in
/// azimuth. The collars' ideal height is sqrt(4 pi / N) (near-square cells);
/// m_i is the collar's ideal area over the cell area, rounded with the
/// rounding error carried to the next collar, and the collar boundaries are
/// then moved so that each collar's area is exactly m_i cells.
/// Cell 0 is the north cap (+z), cell N-1 the south cap.
///
/// MakeInwardSphere: the closed UV sphere the fov study puts its sensor in, so that every beam
/// returns.

#include <vector>

#include <Eigen/Core>

#include "spinner/physics/scene.h"

namespace spinner::examples {

class EqualAreaSphereGrid {
 public:
  /// Throws std::invalid_argument unless num_cells >= 3.
  explicit EqualAreaSphereGrid(int num_cells);

  int num_cells() const { return num_cells_; }
  double cell_area_sr() const;
  /// The cell of a direction (need not be unit; must be nonzero).
  int CellOf(const Eigen::Vector3d& direction) const;
  /// Collar structure: z = cos(colatitude) at the collars' boundaries (from
  /// the north cap down, num_collars() + 1 values), cells per collar.
  int num_collars() const { return static_cast<int>(cells_.size()); }
  const std::vector<double>& boundaries_z() const { return z_; }
  const std::vector<int>& cells_per_collar() const { return cells_; }

 private:
  int num_cells_;
  std::vector<double> z_;     // z_[0] = north cap's edge, ..., z_[n] = south cap's edge
  std::vector<int> cells_;    // per collar
  std::vector<int> first_;    // first cell index per collar
};

/// A closed UV sphere of radius `radius_m` about the origin, its triangles facing in: n_lat
/// rings of n_lon quads from pole to pole (named "sphere", reflectivity 0.9).
physics::TriangleMesh MakeInwardSphere(double radius_m, int n_lon, int n_lat);

}  // namespace spinner::examples
