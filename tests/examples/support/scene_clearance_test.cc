#include "examples/support/scene_clearance.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>

#include <Eigen/Geometry>

#include "spinner/physics/scene_generators.h"

namespace spinner::examples {
namespace {

using Eigen::Vector3d;

/// Independent truth: the nearest point of the triangle's plane if its projection is inside
/// (barycentric coordinates from areas), else the nearest of the three edges.
double BruteTriangleDistance(const Vector3d& p, const Vector3d& a, const Vector3d& b, const Vector3d& c) {
  auto segment = [&](const Vector3d& u, const Vector3d& v) {
    const double l2 = (v - u).squaredNorm();
    const double t = l2 > 0 ? std::clamp((p - u).dot(v - u) / l2, 0.0, 1.0) : 0.0;
    return (u + t * (v - u) - p).norm();
  };
  double d = std::min({segment(a, b), segment(b, c), segment(c, a)});
  const Vector3d n = (b - a).cross(c - a);
  if (n.squaredNorm() > 1e-12 * (b - a).squaredNorm() * (c - a).squaredNorm()) {  // not degenerate
    const Vector3d q = p - n.dot(p - a) / n.squaredNorm() * n;
    const double wa = n.dot((b - q).cross(c - q)), wb = n.dot((c - q).cross(a - q)), wc = n.dot((a - q).cross(b - q));
    if (wa >= 0 && wb >= 0 && wc >= 0) d = std::min(d, (p - q).norm());
  }
  return d;
}

double BruteSceneDistance(const physics::Scene& scene, const Vector3d& p, int* mesh) {
  double best = std::numeric_limits<double>::infinity();
  for (int m = 0; m < scene.num_meshes(); ++m) {
    const auto& mm = scene.mesh(m);
    for (const auto& t : mm.triangles) {
      const double d = BruteTriangleDistance(p, mm.vertices[t[0]].cast<double>(), mm.vertices[t[1]].cast<double>(),
                                             mm.vertices[t[2]].cast<double>());
      if (d < best) {
        best = d;
        *mesh = m;
      }
    }
  }
  return best;
}

/// A box of half sizes h, rotated by R about its centre c: 12 triangles.
physics::TriangleMesh Box(const std::string& name, const Vector3d& c, const Vector3d& h, const Eigen::Matrix3d& R) {
  physics::TriangleMesh m{name, {}, {}, 0.3f};
  for (int k = 0; k < 8; ++k) {
    const Vector3d s((k & 1) ? 1 : -1, (k & 2) ? 1 : -1, (k & 4) ? 1 : -1);
    m.vertices.push_back((c + R * s.cwiseProduct(h)).cast<float>());
  }
  const int f[12][3] = {{0, 2, 1}, {1, 2, 3}, {4, 5, 6}, {5, 7, 6}, {0, 1, 4}, {1, 5, 4},
                        {2, 6, 3}, {3, 6, 7}, {0, 4, 2}, {2, 4, 6}, {1, 3, 5}, {3, 7, 5}};
  for (const auto& t : f) m.triangles.emplace_back(t[0], t[1], t[2]);
  return m;
}

physics::Scene BoxScene() {
  physics::Scene scene;
  physics::TriangleMesh ground{
      "ground", {{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}}, {{0, 1, 2}, {0, 2, 3}}};
  scene.AddMesh(ground);
  scene.AddMesh(Box("a", {1, 2, 1.3}, {0.5, 0.8, 1.0}, Eigen::Matrix3d::Identity()));  // 0.3 m off the ground
  const Eigen::Matrix3d tilt = Eigen::AngleAxisd(0.7, Vector3d(1, 2, 3).normalized()).matrix();
  scene.AddMesh(Box("b", {-3, 0.5, 2}, {1.2, 0.3, 0.6}, tilt));
  scene.AddMesh(Box("c", {4, -4, 3}, {0.2, 2.0, 0.2}, Eigen::AngleAxisd(-0.4, Vector3d::UnitZ()).matrix()));
  scene.Commit();
  return scene;
}

TEST(ClosestPointOnTriangleTest, MatchesTheBruteForceDistanceInEveryRegion) {
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 1.0);
  for (int trial = 0; trial < 20000; ++trial) {
    const Vector3d a(n(rng), n(rng), n(rng)), b(n(rng), n(rng), n(rng)), p(2 * n(rng), 2 * n(rng), 2 * n(rng));
    // Every tenth triangle degenerate (c on the line ab, or c = a).
    const Vector3d random(n(rng), n(rng), n(rng));
    const Vector3d c = trial % 10 == 3 ? Vector3d(a + 0.3 * (b - a)) : trial % 10 == 7 ? a : random;
    const Vector3d q = ClosestPointOnTriangle(p, a, b, c);
    ASSERT_NEAR((q - p).norm(), BruteTriangleDistance(p, a, b, c), 1e-9) << "trial " << trial;
  }
}

TEST(SceneClearanceTest, MatchesBruteForceAroundBoxes) {
  const physics::Scene scene = BoxScene();
  const SceneClearance clearance(scene);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> ux(-7, 7), uz(-1, 6);
  int near_boxes = 0;
  for (int trial = 0; trial < 3000; ++trial) {
    const Vector3d p(ux(rng), ux(rng), uz(rng));
    int truth_mesh = -1, mesh = -2;
    const double truth = BruteSceneDistance(scene, p, &truth_mesh);
    ASSERT_NEAR(clearance.Distance(p, std::numeric_limits<double>::infinity(), &mesh), truth, 1e-9)
        << p.transpose();
    // With a cut-off: min(truth, cut-off), and the mesh only when nearer.
    const double cut = 1.0;
    ASSERT_NEAR(clearance.Distance(p, cut, &mesh), std::min(truth, cut), 1e-9) << p.transpose();
    if (truth < cut - 1e-9) {
      EXPECT_EQ(mesh, truth_mesh);
      near_boxes += truth_mesh > 0;
    } else if (truth > cut + 1e-9) {
      EXPECT_EQ(mesh, -1);
    }
  }
  EXPECT_GT(near_boxes, 100);
}

TEST(SceneClearanceTest, KnownDistancesAndTheCutOff) {
  physics::Scene scene;
  scene.AddMesh({"plane", {{-10, -10, 0}, {10, -10, 0}, {10, 10, 0}, {-10, 10, 0}}, {{0, 1, 2}, {0, 2, 3}}});
  scene.Commit();
  const SceneClearance clearance(scene);
  int mesh = -2;
  EXPECT_NEAR(clearance.Distance({1.3, -2.1, 0.7}), 0.7, 1e-12);
  EXPECT_NEAR(clearance.Distance({1.3, -2.1, -0.45}), 0.45, 1e-12);
  EXPECT_NEAR(clearance.Distance({13, 14, 0}, 10.0), 5.0, 1e-12);    // beyond the corner (10, 10)
  EXPECT_NEAR(clearance.Distance({0, 12, 1.5}, 10.0), 2.5, 1e-12);   // beyond the edge y = 10
  EXPECT_DOUBLE_EQ(clearance.Distance({2, 3, 8.0}, 5.0, &mesh), 5.0);  // nothing within 5 m
  EXPECT_EQ(mesh, -1);
  EXPECT_DOUBLE_EQ(clearance.Distance({100, 3, 8.0}, 5.0), 5.0);      // far outside the grid
  EXPECT_NEAR(clearance.Distance({2, 3, 8.0}, 8.5, &mesh), 8.0, 1e-12);
  EXPECT_EQ(mesh, 0);
  EXPECT_NEAR(clearance.Distance({200, 0, 0}, std::numeric_limits<double>::infinity()), 190.0, 1e-9);

  physics::Scene open;
  open.AddMesh({"tri", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}});
  EXPECT_THROW(SceneClearance{open}, std::invalid_argument);  // not committed
  try {
    clearance.Distance({NAN, 0, 0});
    ADD_FAILURE();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("SceneClearance::Distance"), std::string::npos);
  }
  EXPECT_THROW(clearance.Distance({0, 0, 1}, -1.0), std::invalid_argument);
}

TEST(SceneClearanceTest, GarageMatchesBruteForce) {
  const physics::Scene garage = physics::MakeGarage({});
  const SceneClearance clearance(garage);
  std::mt19937 rng(3);
  const Eigen::AlignedBox3d& b = garage.stats().bounds_W;
  std::uniform_real_distribution<double> ux(b.min().x() - 1, b.max().x() + 1), uy(b.min().y() - 1, b.max().y() + 1),
      uz(b.min().z() - 0.5, b.max().z() + 0.5);
  for (int trial = 0; trial < 300; ++trial) {
    const Vector3d p(ux(rng), uy(rng), uz(rng));
    int truth_mesh = -1, mesh = -1;
    const double truth = BruteSceneDistance(garage, p, &truth_mesh);
    ASSERT_NEAR(clearance.Distance(p, 5.0, &mesh), std::min(truth, 5.0), 1e-9) << p.transpose();
  }
}

TEST(SceneClearanceTest, ForestQueriesAreFastAndExact) {
  physics::ForestOptions forest;
  const auto t0 = std::chrono::steady_clock::now();
  const physics::Scene scene = physics::MakeForest(forest);
  const auto t1 = std::chrono::steady_clock::now();
  const SceneClearance clearance(scene);
  const auto t2 = std::chrono::steady_clock::now();
  // An 80 s flight at 10 Hz: 800 queries 1.6 m above the terrain.
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> ux(0.0, forest.size_x_m), uy(0.0, forest.size_y_m);
  std::vector<Vector3d> points;
  for (int k = 0; k < 800; ++k) {
    const double x = ux(rng), y = uy(rng);
    points.emplace_back(x, y, physics::ForestTerrainHeight(forest, x, y) + 1.6);
  }
  std::vector<double> d(points.size());
  const auto t3 = std::chrono::steady_clock::now();
  for (std::size_t k = 0; k < points.size(); ++k) d[k] = clearance.Distance(points[k], 5.0);
  const auto t4 = std::chrono::steady_clock::now();
  auto s = [](auto a, auto b) { return std::chrono::duration<double>(b - a).count(); };
  std::printf("forest: %lld triangles, clearance grid %d x %d x %d cells of %.2f m; scene %.3f s, "
              "clearance build %.3f s, 800 queries %.4f s (%.1f us each)\n",
              static_cast<long long>(scene.num_triangles()), clearance.grid_size().x(), clearance.grid_size().y(),
              clearance.grid_size().z(), clearance.grid_cell_m(), s(t0, t1), s(t1, t2), s(t3, t4),
              1e6 * s(t3, t4) / 800);
  EXPECT_LT(s(t3, t4), 1.0);
  for (std::size_t k = 0; k < points.size(); k += 16) {  // 50 against brute force
    int mesh = -1;
    ASSERT_NEAR(d[k], std::min(5.0, BruteSceneDistance(scene, points[k], &mesh)), 1e-9) << points[k].transpose();
  }
}

}  // namespace
}  // namespace spinner::examples
