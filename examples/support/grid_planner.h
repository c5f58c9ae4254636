#pragma once
/// @file
/// Grid planner: A* on a 2-D occupancy grid, obstacle inflation and path shortcutting, for
/// waypoint missions (spinner-navigate). Pure geometry: no physics, no systems.
///
/// Grid: cell (i, j) covers [x0 + i c, x0 + (i + 1) c) x [y0 + j c, y0 + (j + 1) c), c = cell_m,
/// stored row-major in x (index i + nx j). Everything outside the grid counts as occupied, so a
/// plan never leaves it.
///
/// Algorithms (N = nx ny cells):
///  - Inflate: every cell whose centre is within radius of an occupied cell's centre becomes
///    occupied, exactly (Euclidean, squared distances in integer cell units). A disk of offsets
///    is stamped around each occupied cell that has a free 4-neighbour (the nearest occupied
///    cell to a free cell always has one: stepping from it towards the free cell along the
///    dominant axis would get strictly closer), so O(boundary cells x disk area).
///  - PlanPath: 8-connected A* with step costs c and c sqrt(2), the octile heuristic
///    c (dmax + (sqrt(2) - 1) dmin) (admissible and consistent, so the first expansion of the
///    goal is optimal), a diagonal step allowed only if both orthogonal neighbours are free
///    (no corner cutting). Binary heap with lazy deletion; O(N log N) time, O(N) memory.
///  - SegmentFree: exact grid traversal of the segment (Amanatides & Woo); where it passes
///    through a grid vertex both cells beside the vertex are tested too (conservative).
///  - SimplifyPath: greedy line of sight -- from the last kept point, skip ahead while the
///    segment to the next point is free; then split every segment longer than max_spacing_m
///    into equal pieces. O(path length x segment cells).
///
/// A path from PlanPath or SimplifyPath touches only free cells, so with obstacles rasterized
/// conservatively and inflated by r every point of it is at least r - c sqrt(2) from them.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

namespace spinner::examples {

struct OccupancyGrid2d {
  double x0_m = 0.0, y0_m = 0.0;   ///< corner of cell (0, 0), world xy
  double cell_m = 0.25;            ///< side of a (square) cell
  int nx = 0, ny = 0;
  std::vector<std::uint8_t> occupied;  ///< nx * ny, index i + nx * j; 1 = blocked

  /// A grid of nx x ny free cells.
  static OccupancyGrid2d Free(double x0_m, double y0_m, double cell_m, int nx, int ny);

  bool Inside(int i, int j) const { return i >= 0 && j >= 0 && i < nx && j < ny; }
  /// Outside the grid counts as occupied.
  bool Occupied(int i, int j) const { return !Inside(i, j) || occupied[i + nx * j] != 0; }
  void Set(int i, int j, bool blocked) { occupied[i + nx * j] = blocked ? 1 : 0; }
  /// The cell of a point (floor); false if the point is outside the grid (or not finite).
  bool CellOf(const Eigen::Vector2d& p, int* i, int* j) const;
  Eigen::Vector2d Center(int i, int j) const;
  int CountOccupied() const;
};

/// Every cell whose centre is within radius_m (inclusive) of an occupied cell's centre becomes
/// occupied. Throws std::invalid_argument for a malformed grid (cell_m <= 0, occupied.size()
/// != nx ny) or a negative or non-finite radius.
OccupancyGrid2d Inflate(const OccupancyGrid2d& grid, double radius_m);

/// The shortest 8-connected path (no corner cutting) from start to goal, world xy: start,
/// the centres of the cells between, goal (just {start, goal} if they share a cell); its
/// length is the octile distance of the cell path, up to the ends' offsets from their
/// centres. std::nullopt if the goal cannot be reached. Throws std::invalid_argument naming
/// "start" or "goal" (and the point and its cell) if it is outside the grid or in an occupied
/// cell, or for a malformed grid.
std::optional<std::vector<Eigen::Vector2d>> PlanPath(const OccupancyGrid2d& grid, const Eigen::Vector2d& start,
                                                     const Eigen::Vector2d& goal);

/// True if every cell the segment a-b passes through is free (false if it leaves the grid).
bool SegmentFree(const OccupancyGrid2d& grid, const Eigen::Vector2d& a, const Eigen::Vector2d& b);

/// Shortcuts `path` by line of sight on `grid` and subdivides it so that consecutive points are
/// at most max_spacing_m apart; keeps the first and last points exactly. If a segment of the
/// input is not free it is kept as is (never made worse). Throws std::invalid_argument if
/// max_spacing_m is not positive.
std::vector<Eigen::Vector2d> SimplifyPath(const OccupancyGrid2d& grid, const std::vector<Eigen::Vector2d>& path,
                                          double max_spacing_m);

/// Sum of the segment lengths.
double PathLength(const std::vector<Eigen::Vector2d>& path);

}  // namespace spinner::examples
