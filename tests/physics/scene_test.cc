// Scene, its Embree ray caster against analytic geometry and against the
// brute-force double-precision query, the garage and forest generators, OBJ.
#include "spinner/physics/scene.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>

#include <gtest/gtest.h>

#include "spinner/physics/obj_loader.h"
#include "spinner/physics/scene_generators.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::physics {
namespace {

constexpr double kPi = 3.14159265358979323846;

TriangleMesh Quad(const std::string& name, double half, double z, float reflectivity = 0.5f) {
  TriangleMesh m{name, {}, {}, reflectivity};
  m.vertices = {{static_cast<float>(-half), static_cast<float>(-half), static_cast<float>(z)},
                {static_cast<float>(half), static_cast<float>(-half), static_cast<float>(z)},
                {static_cast<float>(half), static_cast<float>(half), static_cast<float>(z)},
                {static_cast<float>(-half), static_cast<float>(half), static_cast<float>(z)}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

TEST(SceneTest, RayAtAPlaneReturnsTheAnalyticRange) {
  Scene scene;
  scene.AddMesh(Quad("floor", 200.0, 0.0));
  scene.Commit();
  const Eigen::Vector3d origin(0.3, -0.2, 1.5);
  for (double elevation_deg : {-90.0, -60.0, -30.0, -10.0, -5.0, -2.0}) {
    for (double azimuth_deg : {0.0, 37.0, 145.0, 260.0}) {
      const double el = elevation_deg * kPi / 180, az = azimuth_deg * kPi / 180;
      const Eigen::Vector3d d(std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el));
      const double expected = origin.z() / std::sin(-el);
      const auto hit = scene.CastRay(origin, d);
      ASSERT_TRUE(hit.has_value()) << elevation_deg;
      EXPECT_NEAR(hit->distance_m, expected, 2e-6 * expected) << elevation_deg << " " << azimuth_deg;
      EXPECT_NEAR(hit->point_W.z(), 0.0, 1e-5);
      EXPECT_NEAR(hit->normal_W.z(), 1.0, 1e-12);  // facing the origin, above
      EXPECT_EQ(hit->mesh, 0);
      EXPECT_FLOAT_EQ(hit->reflectivity, 0.5f);
      const auto exact = scene.CastRayExact(origin, d);
      ASSERT_TRUE(exact.has_value());
      EXPECT_NEAR(exact->distance_m, expected, 1e-12 * expected);
    }
  }
  // Upwards there is nothing; t_max cuts the floor off.
  EXPECT_FALSE(scene.CastRay(origin, Eigen::Vector3d::UnitZ()).has_value());
  EXPECT_FALSE(scene.CastRay(origin, -Eigen::Vector3d::UnitZ(), 0.0, 1.4).has_value());
  EXPECT_TRUE(scene.CastRay(origin, -Eigen::Vector3d::UnitZ(), 0.0, 1.6).has_value());
  // From below the normal faces down (towards the origin).
  const auto below = scene.CastRay({0, 0, -2}, Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(below.has_value());
  EXPECT_NEAR(below->normal_W.z(), -1.0, 1e-12);
  EXPECT_NEAR(below->distance_m, 2.0, 1e-6);
}

TEST(SceneTest, EmbreeAgreesWithTheExactQueryInTheGarage) {
  const Scene garage = MakeGarage(GarageOptions{});
  std::mt19937_64 gen(7);
  std::uniform_real_distribution<double> ux(1.0, 39.0), uy(1.0, 29.0), uz(0.3, 2.3), u(-1.0, 1.0);
  int hits = 0;
  std::vector<float> o3[3], d3[3];
  std::vector<std::optional<RayHit>> single;
  for (int i = 0; i < 300; ++i) {
    const Eigen::Vector3d o(ux(gen), uy(gen), uz(gen));
    Eigen::Vector3d d(u(gen), u(gen), u(gen));
    d.normalize();
    const auto fast = garage.CastRay(o, d);
    const auto exact = garage.CastRayExact(o, d);
    ASSERT_EQ(fast.has_value(), exact.has_value()) << i;
    single.push_back(fast);
    for (int k = 0; k < 3; ++k) {
      o3[k].push_back(static_cast<float>(o[k]));
      d3[k].push_back(static_cast<float>(d[k]));
    }
    if (!fast) continue;
    ++hits;
    EXPECT_NEAR(fast->distance_m, exact->distance_m, 1e-4) << i;
    EXPECT_NEAR(std::abs(fast->normal_W.dot(exact->normal_W)), 1.0, 1e-6) << i;
  }
  EXPECT_GT(hits, 250);  // closed but for the ramp's opening
  // The batch query gives the same answers.
  std::vector<RayBatchHit> batch(single.size());
  const RayBatch rays{o3[0].data(), o3[1].data(), o3[2].data(), d3[0].data(), d3[1].data(), d3[2].data()};
  garage.CastRays(static_cast<int>(single.size()), rays, 0.0f, std::numeric_limits<float>::infinity(), batch.data());
  for (size_t i = 0; i < single.size(); ++i) {
    ASSERT_EQ(batch[i].mesh >= 0, single[i].has_value()) << i;
    if (!single[i]) continue;
    EXPECT_EQ(batch[i].mesh, single[i]->mesh);
    EXPECT_NEAR(batch[i].t, single[i]->distance_m, 1e-6 * single[i]->distance_m);
  }
}

TEST(SceneTest, GarageMatchesItsSpecification) {
  const GarageOptions options;
  EXPECT_GE(GarageFloorArea(options), 1000.0);
  const Scene garage = MakeGarage(options);
  const SceneStats& s = garage.stats();
  EXPECT_NEAR(s.bounds_W.min().z(), 0.0, 1e-6);
  EXPECT_NEAR(s.bounds_W.max().z(), 2.6, 1e-6);
  EXPECT_NEAR(s.bounds_W.sizes().x(), 40.0, 1e-6);
  EXPECT_NEAR(s.bounds_W.sizes().y(), 30.0, 1e-6);
  EXPECT_GT(s.build_time_s, 0.0);
  EXPECT_GT(s.embree_bytes, 0);
  EXPECT_GE(s.embree_peak_bytes, s.embree_bytes);
  int cars = 0;
  bool pillars = false, ramp = false;
  for (int m = 0; m < garage.num_meshes(); ++m) {
    const std::string& name = garage.mesh(m).name;
    cars += name.rfind("car_", 0) == 0;
    if (name == "pillars") {
      pillars = true;
      EXPECT_GE(garage.mesh(m).num_triangles(), 8 * 8);  // >= 8 pillars of 4 sides
    }
    ramp = ramp || name == "ramp";
  }
  EXPECT_GT(cars, 20);
  EXPECT_TRUE(pillars);
  EXPECT_TRUE(ramp);
  // Floor to ceiling is 2.6 m in an aisle (y = 7.5 lies between the south row and the middle row).
  const auto up = garage.CastRay({20.0, 7.5, 1.0}, Eigen::Vector3d::UnitZ());
  const auto down = garage.CastRay({20.0, 7.5, 1.0}, -Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(up && down);
  EXPECT_NEAR(up->distance_m + down->distance_m, 2.6, 1e-5);
  EXPECT_EQ(garage.mesh(up->mesh).name, "ceiling");
  EXPECT_EQ(garage.mesh(down->mesh).name, "floor");
  // Along the aisle a ray meets the east wall, 40 m from the west one.
  const auto east = garage.CastRay({0.5, 7.5, 1.0}, Eigen::Vector3d::UnitX());
  ASSERT_TRUE(east);
  EXPECT_NEAR(east->distance_m, 39.5, 1e-4);
  // Above the ramp's high end the ceiling is open.
  EXPECT_FALSE(garage.CastRay({1.0, 15.0, 2.55}, Eigen::Vector3d::UnitZ()).has_value());
}

TEST(SceneTest, GeneratorsAreDeterministicPerSeed) {
  GarageOptions g;
  const auto a = MakeGarageMeshes(g), b = MakeGarageMeshes(g);
  ASSERT_EQ(a.size(), b.size());
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, b[i].name);
    EXPECT_EQ(a[i].reflectivity, b[i].reflectivity);
    ASSERT_EQ(a[i].vertices.size(), b[i].vertices.size());
    for (size_t k = 0; k < a[i].vertices.size(); ++k) EXPECT_EQ(a[i].vertices[k], b[i].vertices[k]);
    EXPECT_EQ(a[i].triangles, b[i].triangles);
  }
  g.seed = 2;
  const auto c = MakeGarageMeshes(g);
  bool differs = c.size() != a.size();
  for (size_t i = 0; i < std::min(a.size(), c.size()) && !differs; ++i) differs = a[i].vertices != c[i].vertices;
  EXPECT_TRUE(differs);

  ForestOptions f;
  f.size_x_m = f.size_y_m = 30.0;
  const auto fa = MakeForestMeshes(f), fb = MakeForestMeshes(f);
  ASSERT_EQ(fa.size(), 3u);
  for (size_t i = 0; i < fa.size(); ++i) {
    EXPECT_EQ(fa[i].vertices, fb[i].vertices);
    EXPECT_EQ(fa[i].triangles, fb[i].triangles);
  }
  f.seed = 9;
  EXPECT_NE(MakeForestMeshes(f)[1].vertices, fa[1].vertices);
}

TEST(SceneTest, ForestHasTheRequestedDensityAndVariedTrees) {
  ForestOptions f;
  f.size_x_m = f.size_y_m = 50.0;
  for (double density : {0.02, 0.1, 0.3}) {
    f.density_trees_per_m2 = density;
    EXPECT_NEAR(ForestTreeCount(f), density * 2500.0, 0.1 * density * 2500.0 + 2) << density;
  }
  f.density_trees_per_m2 = 0.1;
  const auto meshes = MakeForestMeshes(f);
  const TriangleMesh& trunks = meshes[1];
  ASSERT_EQ(trunks.num_vertices() % 16, 0);  // 8 sides, bottom and top ring
  double min_tilt = 90, max_tilt = 0, min_len = 1e9, max_len = 0, min_r = 1e9, max_r = 0;
  for (int t = 0; t < trunks.num_vertices() / 16; ++t) {
    Eigen::Vector3d bottom = Eigen::Vector3d::Zero(), top = Eigen::Vector3d::Zero();
    for (int i = 0; i < 8; ++i) {
      bottom += trunks.vertices[static_cast<size_t>(16 * t + 2 * i)].cast<double>() / 8;
      top += trunks.vertices[static_cast<size_t>(16 * t + 2 * i + 1)].cast<double>() / 8;
    }
    const Eigen::Vector3d axis = top - bottom;
    const double tilt = std::acos(axis.normalized().z()) * 180 / kPi;
    const double r = (trunks.vertices[static_cast<size_t>(16 * t)].cast<double>() - bottom).norm();
    min_tilt = std::min(min_tilt, tilt);
    max_tilt = std::max(max_tilt, tilt);
    min_len = std::min(min_len, axis.norm());
    max_len = std::max(max_len, axis.norm());
    min_r = std::min(min_r, r);
    max_r = std::max(max_r, r);
  }
  EXPECT_LT(min_tilt, 1.0);
  EXPECT_GT(max_tilt, 8.0);
  EXPECT_LE(max_tilt, 10.0 + 1e-3);
  EXPECT_GT(max_len / min_len, 2.0);
  EXPECT_GT(max_r / min_r, 2.0);

  // The terrain is uneven and the mesh meets ForestTerrainHeight at its vertices.
  f.clearing_radius_m = 6.0;
  f.clear_x_m = 25.0;
  f.clear_y_m = 25.0;
  const Scene forest = MakeForest(f);
  double zmin = 1e9, zmax = -1e9;
  for (int i = 22; i <= 28; ++i) {
    for (int j = 22; j <= 28; ++j) {
      const double z = ForestTerrainHeight(f, i, j);
      zmin = std::min(zmin, z);
      zmax = std::max(zmax, z);
      const auto hit = forest.CastRay({static_cast<double>(i), static_cast<double>(j), z + 1.0}, -Eigen::Vector3d::UnitZ());
      ASSERT_TRUE(hit);
      EXPECT_EQ(forest.mesh(hit->mesh).name, "terrain");
      EXPECT_NEAR(hit->point_W.z(), z, 2e-5) << i << " " << j;
    }
  }
  double span_min = 1e9, span_max = -1e9;
  for (int i = 0; i <= 50; i += 5) {
    for (int j = 0; j <= 50; j += 5) {
      span_min = std::min(span_min, ForestTerrainHeight(f, i, j));
      span_max = std::max(span_max, ForestTerrainHeight(f, i, j));
    }
  }
  EXPECT_GT(span_max - span_min, 0.5);
}

TEST(SceneTest, SurfaceVoxelsOfAQuad) {
  Scene scene;
  TriangleMesh q = Quad("q", 0.49, 0.1);
  scene.AddMesh(q);
  // A 1 m x 1 m square at z = 0.1 centred at the origin, on a grid shifted by half a voxel.
  const auto voxels = scene.CalcSurfaceVoxels(0.2, Eigen::Vector3d(-0.5, -0.5, 0.0));
  EXPECT_EQ(voxels.size(), 25u);
  for (std::int64_t key : voxels) {
    const Eigen::Vector3i v = UnpackVoxel(key);
    EXPECT_EQ(v.z(), 0);
    EXPECT_GE(v.x(), 0);
    EXPECT_LT(v.x(), 5);
    EXPECT_EQ(PackVoxel(v), key);
  }
  EXPECT_EQ(UnpackVoxel(PackVoxel(Eigen::Vector3i(-7, 12, -300))), Eigen::Vector3i(-7, 12, -300));
}

TEST(SceneTest, ErrorsNameTheMeshAndTheProblem) {
  Scene scene;
  TriangleMesh bad = Quad("broken", 1.0, 0.0);
  bad.triangles.emplace_back(0, 1, 7);
  EXPECT_MESSAGE(scene.AddMesh(bad), "mesh 'broken'", "triangle 2", "[0, 4)");
  TriangleMesh dark = Quad("shiny", 1.0, 0.0, 1.5f);
  EXPECT_MESSAGE(scene.AddMesh(dark), "'shiny'", "reflectivity");
  EXPECT_MESSAGE(scene.CastRay({0, 0, 1}, {0, 0, -1}), "not committed");
  scene.AddMesh(Quad("ok", 1.0, 0.0));
  scene.Commit();
  EXPECT_MESSAGE(scene.CastRay({0, 0, 1}, {0, 0, -2}), "unit vector");
  EXPECT_MESSAGE(scene.AddMesh(Quad("late", 1.0, 0.0)), "'late'", "already committed");
  EXPECT_MESSAGE(scene.Commit(), "already committed");
  GarageOptions g;
  g.width_m = 20.0;
  EXPECT_MESSAGE(MakeGarageMeshes(g), "width_m", "too small");
  g = GarageOptions{};
  g.car_occupancy = 1.5;
  EXPECT_MESSAGE(MakeGarageMeshes(g), "car_occupancy");
  ForestOptions f;
  f.density_trees_per_m2 = -1.0;
  EXPECT_MESSAGE(MakeForestMeshes(f), "density_trees_per_m2");
}

constexpr const char* kCubeObj = R"(mtllib cube.mtl
o box
v 0 0 0
v 1 0 0
v 1 1 0
v 0 1 0
v 0 0 1
v 1 0 1
v 1 1 1
v 0 1 1
usemtl grey
f 1 4 3 2
f 5 6 7 8
f 1 2 6 5
f 2 3 7 6
f 3 4 8 7
f 4 1 5 8
)";
constexpr const char* kCubeMtl = "newmtl grey\nKd 0.6 0.6 0.3\n";

TEST(SceneTest, ObjMeshesLoadAndCast) {
  ObjLoadOptions options;
  options.scale = 2.0;
  options.X_WO.translation() = Eigen::Vector3d(10, 0, 0);
  const auto meshes = ParseObjMeshes(kCubeObj, kCubeMtl, "cube", options);
  ASSERT_EQ(meshes.size(), 1u);
  EXPECT_EQ(meshes[0].name, "box");
  EXPECT_EQ(meshes[0].num_triangles(), 12);
  EXPECT_EQ(meshes[0].num_vertices(), 8);
  EXPECT_NEAR(meshes[0].reflectivity, 0.5f, 1e-6);
  EXPECT_NEAR(meshes[0].CalcSurfaceArea(), 24.0, 1e-9);
  Scene scene;
  scene.AddMesh(meshes[0]);
  scene.Commit();
  const auto hit = scene.CastRay({0, 1, 1}, Eigen::Vector3d::UnitX());
  ASSERT_TRUE(hit);
  EXPECT_NEAR(hit->distance_m, 10.0, 1e-5);
  EXPECT_NEAR(hit->normal_W.x(), -1.0, 1e-9);

  // From a file (the mtl next to it), and the errors.
  const auto dir = std::filesystem::temp_directory_path() / "spinner_scene_test";
  std::filesystem::create_directories(dir);
  std::ofstream(dir / "cube.obj") << kCubeObj;
  std::ofstream(dir / "cube.mtl") << kCubeMtl;
  const auto loaded = LoadObjMeshes(dir / "cube.obj");
  ASSERT_EQ(loaded.size(), 1u);
  EXPECT_NEAR(loaded[0].reflectivity, 0.5f, 1e-6);
  EXPECT_NEAR(loaded[0].CalcSurfaceArea(), 6.0, 1e-9);
  EXPECT_MESSAGE(LoadObjMeshes(dir / "missing.obj"), "missing.obj", "no such file");
  std::ofstream(dir / "empty.obj") << "v 0 0 0\n";
  EXPECT_MESSAGE(LoadObjMeshes(dir / "empty.obj"), "empty.obj", "no triangles");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace spinner::physics
