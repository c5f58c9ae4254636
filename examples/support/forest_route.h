#pragma once
/// @file
/// Forest routes: waypoints at a constant height above the terrain through a procedural forest
/// (physics::MakeForest), for spinner-navigate.
///
/// Pipeline (T triangles, N = grid cells):
///  1. Obstacles, RasterizeForestObstacles: the part of every non-"terrain" triangle (trunks,
///     crowns) whose height above the terrain, h = z - ForestTerrainHeight(x, y), is in the
///     band [altitude - band, altitude + band]. Each triangle is taken in (x, y, h) coordinates,
///     h evaluated exactly at its vertices and linear between them -- split at the midpoint of
///     its longest xy edge until every xy edge is under 1 m, so the terrain's curvature moves
///     the band by at most a few centimetres -- then clipped by the planes h = lo and h = hi
///     (Sutherland-Hodgman), and every grid cell that the clipped convex polygon's xy shadow
///     touches is marked (separating-axis test per cell of its box; conservative). A leaning
///     trunk's side spans the tree's whole height, so clipping first is what keeps its
///     shadow to the trunk's width. O(T + marked cells).
///  2. Inflate by clearance_m, exact Euclidean (grid_planner.h).
///  3. PlanPath (8-connected A*), SimplifyPath (line of sight, then max_spacing_m), on the
///     inflated grid, which covers the forest's extent [0, size_x] x [0, size_y].
///  4. z = ForestTerrainHeight(x, y) + altitude_m at every waypoint.
///
/// Guarantee: every point of the xy route is at least clearance_m - cell_m sqrt(2) (in xy)
/// from the in-band part of every trunk and crown; what lies outside the band is at least
/// band_m above or below the flight height (terrain-relative). The straight 3-D chord between
/// two waypoints does not follow the terrain between them: on the default terrain it leaves
/// the terrain-following height by up to ~0.3 m over 4 m (measured in the tests, where the
/// clearance on the chords stayed as large).
///
/// Density: at the default 1.6 m +- 0.8 m the band reaches into the crowns of the smaller
/// conifers (their crowns start 0.2-0.3 of the tree height up), so the default forest is ~20 %
/// obstacle and ~60 % blocked after inflation, and routes detour (1.8 x the straight line
/// across it in the tests); at 1.2 m they run within 1.15 x. A closed crown crossing the
/// whole band leaves a free ring interior that cannot be reached: a goal inside a crown gets
/// "no path".

#include <Eigen/Core>

#include "spinner/physics/scene.h"
#include "spinner/physics/scene_generators.h"
#include "examples/support/grid_planner.h"

namespace spinner::examples {

struct ForestRouteOptions {
  double altitude_m = 1.6;     ///< flight height above the terrain
  double band_m = 0.8;         ///< obstacles: non-terrain surfaces within altitude +- band above the terrain
  double clearance_m = 0.9;    ///< inflation radius (vehicle + margin)
  double cell_m = 0.2;         ///< grid cell
  double max_spacing_m = 4.0;  ///< waypoint spacing after simplification
};

/// Step 1 of the file comment: the forest's extent [0, size_x] x [0, size_y] at cell_m, with
/// the in-band obstacles marked (not inflated). Throws std::invalid_argument naming the option if an option is not
/// positive (clearance_m may be 0) or not finite.
OccupancyGrid2d RasterizeForestObstacles(const physics::Scene& scene,
                                                            const physics::ForestOptions& forest,
                                                            const ForestRouteOptions& options = {});

/// Waypoints (3 x N, W, N >= 2) from start_xy to goal_xy (first and last columns exactly,
/// in xy) through the forest made by MakeForest(forest) / MakeForestMeshes(forest), at
/// altitude_m above its terrain. Throws std::invalid_argument for bad options, and
/// std::runtime_error naming the problem if there is no route: the start or the goal is
/// outside the forest or blocked (within clearance_m of an obstacle), or no path connects them.
Eigen::Matrix3Xd PlanForestRoute(const physics::Scene& scene, const physics::ForestOptions& forest,
                                 const Eigen::Vector2d& start_xy, const Eigen::Vector2d& goal_xy,
                                 const ForestRouteOptions& options = {});

/// The route's length: the sum of its segments' 3-D lengths (m).
double PathLength(const Eigen::Matrix3Xd& waypoints);

}  // namespace spinner::examples
