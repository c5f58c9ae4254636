#include "examples/support/forest_route.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <functional>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "examples/support/scene_clearance.h"
#include "spinner/physics/scene_generators.h"

namespace spinner::examples {
namespace {

using Eigen::Vector2d;

physics::ForestOptions ClearingForest() {
  physics::ForestOptions forest;  // the defaults: 60 m x 60 m, 0.1 trees / m^2
  forest.seed = 1;
  forest.clearing_radius_m = 3.0;
  forest.clear_x_m = 5.0;
  forest.clear_y_m = 30.0;
  return forest;
}

std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "no throw";
}

/// One forest for all the tests of this file (building it takes a moment).
class ForestRouteTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { scene_ = new physics::Scene(physics::MakeForest(ClearingForest())); }
  static void TearDownTestSuite() {
    delete scene_;
    scene_ = nullptr;
  }
  static physics::Scene* scene_;
};
physics::Scene* ForestRouteTest::scene_ = nullptr;

TEST_F(ForestRouteTest, RasterizationCoversEveryInBandSurfacePoint) {
  const physics::ForestOptions forest = ClearingForest();
  const ForestRouteOptions o;
  const OccupancyGrid2d grid = RasterizeForestObstacles(*scene_, forest, o);
  const double lo = o.altitude_m - o.band_m, hi = o.altitude_m + o.band_m, margin = 0.05;
  int checked = 0;
  for (int m = 0; m < scene_->num_meshes(); ++m) {
    const auto& mesh = scene_->mesh(m);
    if (mesh.name == "terrain") continue;
    for (const auto& t : mesh.triangles) {
      for (int u = 0; u <= 12; ++u) {
        for (int v = 0; u + v <= 12; ++v) {
          const Eigen::Vector3d p = (mesh.vertices[t[0]].cast<double>() * (12 - u - v) +
                                     mesh.vertices[t[1]].cast<double>() * u + mesh.vertices[t[2]].cast<double>() * v) /
                                    12.0;
          const double h = p.z() - physics::ForestTerrainHeight(forest, p.x(), p.y());
          int i, j;
          if (h < lo + margin || h > hi - margin || !grid.CellOf(p.head<2>(), &i, &j)) continue;
          ++checked;
          ASSERT_TRUE(grid.Occupied(i, j)) << mesh.name << " point " << p.transpose() << " h " << h;
        }
      }
    }
  }
  EXPECT_GT(checked, 10000);
  // And the clearing is free.
  int i, j;
  ASSERT_TRUE(grid.CellOf({forest.clear_x_m, forest.clear_y_m}, &i, &j));
  EXPECT_FALSE(grid.Occupied(i, j));
  std::printf("obstacles: %d of %d cells of %.2f m\n", grid.CountOccupied(), grid.nx * grid.ny, grid.cell_m);
}

/// Checks a route against the real 3-D scene: its ends, its height, its spacing, and the
/// clearance at flight altitude of every waypoint and of points every 5 cm along each segment
/// (at least clearance_m - 1.5 cell_m). Prints and returns the length.
double CheckRoute(const physics::Scene& scene, const physics::ForestOptions& forest, const ForestRouteOptions& o,
                  const Vector2d& start, const Vector2d& goal, const Eigen::Matrix3Xd& route, double plan_s) {
  EXPECT_GE(route.cols(), 2);
  EXPECT_EQ(Vector2d(route.col(0).head<2>()), start);
  EXPECT_EQ(Vector2d(route.col(route.cols() - 1).head<2>()), goal);
  const SceneClearance clearance(scene);
  const double required = o.clearance_m - 1.5 * o.cell_m;
  double min_at_altitude = std::numeric_limits<double>::infinity(), min_on_chords = min_at_altitude;
  double max_chord_offset = 0.0;
  for (Eigen::Index k = 0; k < route.cols(); ++k) {
    EXPECT_NEAR(route(2, k), physics::ForestTerrainHeight(forest, route(0, k), route(1, k)) + o.altitude_m, 1e-12);
    if (k == 0) continue;
    const Eigen::Vector3d a = route.col(k - 1), b = route.col(k);
    EXPECT_LE((b - a).head<2>().norm(), o.max_spacing_m + 1e-9);
    const int samples = std::max(1, static_cast<int>(std::ceil((b - a).norm() / 0.05)));
    for (int s = 0; s <= samples; ++s) {
      const Eigen::Vector3d chord = a + (b - a) * (static_cast<double>(s) / samples);
      Eigen::Vector3d p = chord;  // the same xy at flight altitude above the terrain
      p.z() = physics::ForestTerrainHeight(forest, p.x(), p.y()) + o.altitude_m;
      int mesh = -1;
      const double d = clearance.Distance(p, 5.0, &mesh);
      min_at_altitude = std::min(min_at_altitude, d);
      min_on_chords = std::min(min_on_chords, clearance.Distance(chord, 5.0));
      max_chord_offset = std::max(max_chord_offset, std::abs(chord.z() - p.z()));
      EXPECT_GE(d, required) << "segment " << k << " at " << p.transpose() << " (mesh " << mesh << ")";
    }
  }
  const double straight = (goal - start).norm(), length = PathLength(route);
  EXPECT_GE(length, straight);
  std::printf("route (%.1f, %.1f) -> (%.1f, %.1f) at %.1f m +- %.1f m: %.2f m (straight %.2f m, ratio %.3f), %d "
              "waypoints, planned in %.3f s; min clearance %.3f m at flight altitude (required %.2f), %.3f m on the "
              "straight chords (which leave the terrain-following height by up to %.3f m)\n",
              start.x(), start.y(), goal.x(), goal.y(), o.altitude_m, o.band_m, length, straight, length / straight,
              static_cast<int>(route.cols()), plan_s, min_at_altitude, required, min_on_chords, max_chord_offset);
  return length;
}

TEST_F(ForestRouteTest, RouteAcrossTheForestKeepsItsClearance) {
  // The defaults: 1.6 m +- 0.8 m reaches into the crowns of the small conifers, so the forest
  // at flight height is a maze (62 % of the cells blocked after inflation) and the route
  // detours (1.77 x the straight line); it can be no shorter than the grid's optimum allows.
  const physics::ForestOptions forest = ClearingForest();
  const ForestRouteOptions o;
  const Vector2d start(forest.clear_x_m, forest.clear_y_m), goal(55.0, 30.0);
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Matrix3Xd route = PlanForestRoute(*scene_, forest, start, goal, o);
  const double plan_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double length = CheckRoute(*scene_, forest, o, start, goal, route, plan_s);
  // Never longer than the octile-optimal cell path it shortcuts (xy; the terrain adds < 1 %).
  const auto grid = Inflate(RasterizeForestObstacles(*scene_, forest, o), o.clearance_m);
  const auto optimal = PlanPath(grid, start, goal);
  ASSERT_TRUE(optimal.has_value());
  double xy_length = 0.0;
  for (Eigen::Index k = 1; k < route.cols(); ++k) xy_length += (route.col(k) - route.col(k - 1)).head<2>().norm();
  EXPECT_LE(xy_length, PathLength(*optimal) + 1e-9);
  EXPECT_LE(length, 2.0 * (goal - start).norm());
}

TEST_F(ForestRouteTest, RouteIsNearlyStraightBelowTheCrowns) {
  // At 1.2 m +- 0.8 m only the trunks and the lowest crowns are in the band.
  const physics::ForestOptions forest = ClearingForest();
  ForestRouteOptions o;
  o.altitude_m = 1.2;
  const Vector2d start(forest.clear_x_m, forest.clear_y_m), goal(55.0, 30.0);
  const auto t0 = std::chrono::steady_clock::now();
  const Eigen::Matrix3Xd route = PlanForestRoute(*scene_, forest, start, goal, o);
  const double plan_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_LE(CheckRoute(*scene_, forest, o, start, goal, route, plan_s), 1.5 * (goal - start).norm());
}

/// A hand-made "forest" on flat ground (terrain_amplitude_m = 0): 20 m x 20 m.
physics::ForestOptions FlatForest() {
  physics::ForestOptions f;
  f.size_x_m = f.size_y_m = 20.0;
  f.terrain_amplitude_m = 0.0;
  return f;
}

physics::TriangleMesh Ground() {
  return {"terrain", {{0, 0, 0}, {20, 0, 0}, {20, 20, 0}, {0, 20, 0}}, {{0, 1, 2}, {0, 2, 3}}};
}

/// Vertical quads 0..3 m high along the polyline's segments.
physics::TriangleMesh Fence(const std::vector<Vector2d>& corners) {
  physics::TriangleMesh m{"trunks", {}, {}};
  for (std::size_t k = 0; k + 1 < corners.size(); ++k) {
    const int v = m.num_vertices();
    for (const Vector2d& c : {corners[k], corners[k + 1]}) {
      m.vertices.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()), 0.0f);
      m.vertices.emplace_back(static_cast<float>(c.x()), static_cast<float>(c.y()), 3.0f);
    }
    m.triangles.emplace_back(v, v + 2, v + 3);
    m.triangles.emplace_back(v, v + 3, v + 1);
  }
  return m;
}

TEST(ForestRouteGeometryTest, ALeaningTriangleIsClippedToTheBand) {
  // A sliver rising at 45 degrees from x = 2 to x = 12 (z = 10) along y = 10.1: only its part
  // at 0.8 <= z <= 2.4, x in about [2.8, 4.4], is an obstacle.
  physics::Scene scene;
  scene.AddMesh(Ground());
  scene.AddMesh({"trunks", {{2.0f, 10.1f, 0.0f}, {2.2f, 10.1f, 0.0f}, {12.0f, 10.1f, 10.0f}}, {{0, 1, 2}}});
  scene.Commit();
  const OccupancyGrid2d grid = RasterizeForestObstacles(scene, FlatForest());
  int j = 0, i = 0;
  ASSERT_TRUE(grid.CellOf({0.0, 10.1}, &i, &j));
  for (i = 0; i < grid.nx; ++i) {
    const double x = grid.Center(i, j).x();
    if (x > 3.0 && x < 4.3) {
      EXPECT_TRUE(grid.Occupied(i, j)) << "x " << x;
    } else if (x < 2.5 || x > 4.8) {
      EXPECT_FALSE(grid.Occupied(i, j)) << "x " << x;
    }
  }
  EXPECT_LE(grid.CountOccupied(), 12);  // one row of ~9 cells
}

TEST(ForestRouteGeometryTest, AFenceWithAGapIsPassedThroughTheGap) {
  // A closed square fence around (10, 10), then the same with a 3 m gap in its east side.
  const std::vector<Vector2d> closed{{6, 6}, {14, 6}, {14, 14}, {6, 14}, {6, 6}};
  const std::vector<Vector2d> open{{14, 11.5}, {14, 14}, {6, 14}, {6, 6}, {14, 6}, {14, 8.5}};
  const Vector2d inside(10.0, 10.0), outside(18.0, 3.0);
  physics::Scene sealed;
  sealed.AddMesh(Ground());
  sealed.AddMesh(Fence(closed));
  sealed.Commit();
  const std::string e = ErrorOf([&] { PlanForestRoute(sealed, FlatForest(), inside, outside); });
  EXPECT_NE(e.find("PlanForestRoute: no path from the start (10, 10) to the goal (18, 3) keeps clearance_m = "
                   "0.9 m from the trunks and crowns between 0.8 and 2.4 m above the terrain"),
            std::string::npos)
      << e;
  physics::Scene gap;
  gap.AddMesh(Ground());
  gap.AddMesh(Fence(open));
  gap.Commit();
  const ForestRouteOptions o;
  const Eigen::Matrix3Xd route = PlanForestRoute(gap, FlatForest(), inside, outside, o);
  CheckRoute(gap, FlatForest(), o, inside, outside, route, 0.0);
  bool through = false;  // some segment crosses x = 14 inside the gap
  for (Eigen::Index k = 1; k < route.cols(); ++k) {
    const Eigen::Vector3d a = route.col(k - 1), b = route.col(k);
    if ((a.x() - 14.0) * (b.x() - 14.0) <= 0.0 && a.x() != b.x()) {
      const double y = a.y() + (b.y() - a.y()) * (14.0 - a.x()) / (b.x() - a.x());
      EXPECT_GT(y, 8.5 + 0.6);
      EXPECT_LT(y, 11.5 - 0.6);
      through = true;
    }
  }
  EXPECT_TRUE(through);
}

TEST_F(ForestRouteTest, ErrorsSayWhichEndIsBlockedOrOutside) {
  const physics::ForestOptions forest = ClearingForest();
  // A trunk's base: blocked.
  const auto& trunks = scene_->mesh(1);
  ASSERT_EQ(trunks.name, "trunks");
  const Vector2d trunk = trunks.vertices[0].head<2>().cast<double>();
  const Vector2d clear(forest.clear_x_m, forest.clear_y_m);
  std::string e = ErrorOf([&] { PlanForestRoute(*scene_, forest, trunk, clear); });
  EXPECT_NE(e.find("PlanForestRoute: the start ("), std::string::npos) << e;
  EXPECT_NE(e.find("is blocked: within clearance_m = 0.9 m"), std::string::npos) << e;
  e = ErrorOf([&] { PlanForestRoute(*scene_, forest, clear, trunk); });
  EXPECT_NE(e.find("PlanForestRoute: the goal ("), std::string::npos) << e;
  EXPECT_NE(e.find("is blocked"), std::string::npos) << e;
  e = ErrorOf([&] { PlanForestRoute(*scene_, forest, clear, {70.0, 10.0}); });
  EXPECT_NE(e.find("PlanForestRoute: the goal (70, 10) is outside the forest [0, 60] x [0, 60]"), std::string::npos)
      << e;
  ForestRouteOptions bad;
  bad.cell_m = 0.0;
  try {
    PlanForestRoute(*scene_, forest, clear, {55.0, 30.0}, bad);
    ADD_FAILURE();
  } catch (const std::invalid_argument& x) {
    EXPECT_NE(std::string(x.what()).find("ForestRouteOptions: cell_m must be positive, got 0"), std::string::npos);
  }
}

TEST(ForestRoutePathLengthTest, SumsThreeDimensionalSegments) {
  Eigen::Matrix3Xd w(3, 3);
  w << 0, 3, 3, 0, 4, 4, 0, 0, 2;
  EXPECT_DOUBLE_EQ(PathLength(w), 7.0);
  EXPECT_DOUBLE_EQ(PathLength(Eigen::Matrix3Xd(3, 1)), 0.0);
}

}  // namespace
}  // namespace spinner::examples
