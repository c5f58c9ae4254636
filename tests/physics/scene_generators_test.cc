// The generators' features under the crowns and the ceiling (scene_generators.h): the
// forest's low branches, lowered crowns and bushes, the garage's beams, pipes and blocked
// aisle -- each checked against the geometry it promises (scene_test.cc has the defaults).
#include "spinner/physics/scene_generators.h"

#include <algorithm>
#include <cmath>
#include <set>
#include <string>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_utilities/expect_message.h"

namespace spinner::physics {
namespace {

constexpr double kPi = 3.14159265358979323846;

Eigen::Vector3d V(const TriangleMesh& m, int i) { return m.vertices[static_cast<size_t>(i)].cast<double>(); }

const TriangleMesh* Find(const std::vector<TriangleMesh>& meshes, const std::string& name) {
  for (const TriangleMesh& m : meshes) {
    if (m.name == name) return &m;
  }
  return nullptr;
}

/// An octagonal prism of AddTrunk's layout (16 vertices: bottom ring even, top ring odd).
struct Prism {
  Eigen::Vector3d bottom, top;
  double r_bottom, r_top;
};

std::vector<Prism> Prisms(const TriangleMesh& m) {
  std::vector<Prism> out;
  EXPECT_EQ(m.num_vertices() % 16, 0) << m.name;
  for (int p = 0; p + 16 <= m.num_vertices(); p += 16) {
    Prism q{Eigen::Vector3d::Zero(), Eigen::Vector3d::Zero(), 0, 0};
    for (int i = 0; i < 8; ++i) {
      q.bottom += V(m, p + 2 * i) / 8;
      q.top += V(m, p + 2 * i + 1) / 8;
    }
    q.r_bottom = (V(m, p) - q.bottom).norm();
    q.r_top = (V(m, p + 1) - q.top).norm();
    out.push_back(q);
  }
  return out;
}

/// Distance from p to the segment a-b (3-D).
double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d d = b - a;
  const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
  return (a + t * d - p).norm();
}

/// The crowns one by one, in the trees' order: the vertex range of each (a cone has 10
/// vertices and 16 triangles, its first triangle (v+2, v+3, v+1); an ellipsoid 26 and 48).
std::vector<std::pair<int, int>> Crowns(const TriangleMesh& m) {
  std::vector<std::pair<int, int>> out;
  int v = 0;
  size_t t = 0;
  while (t < m.triangles.size()) {
    const bool cone = m.triangles[t] == Eigen::Vector3i(v + 2, v + 3, v + 1);
    const int n = cone ? 10 : 26;
    out.emplace_back(v, v + n);
    v += n;
    t += cone ? 16 : 48;
  }
  EXPECT_EQ(v, m.num_vertices());
  return out;
}

ForestOptions FeatureForest() {
  ForestOptions f;
  f.size_x_m = f.size_y_m = 40.0;
  f.max_branches_per_tree = 4;
  f.low_crowns = true;
  f.bushes_per_m2 = 0.02;
  f.max_lean_deg = 15.0;
  return f;
}

bool SameMesh(const TriangleMesh& a, const TriangleMesh& b) {
  return a.name == b.name && a.reflectivity == b.reflectivity && a.vertices == b.vertices &&
         a.triangles == b.triangles;
}

TEST(SceneGeneratorsTest, ForestFeaturesAreDeterministicAndIndependent) {
  const ForestOptions f = FeatureForest();
  const auto a = MakeForestMeshes(f), b = MakeForestMeshes(f);
  ASSERT_EQ(a.size(), 5u);
  const char* names[] = {"terrain", "trunks", "crowns", "branches", "bushes"};
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].name, names[i]);
    EXPECT_TRUE(SameMesh(a[i], b[i])) << a[i].name;
    EXPECT_GT(a[i].num_triangles(), 0) << a[i].name;
  }
  ForestOptions g = f;
  g.seed = 2;
  const auto c = MakeForestMeshes(g);
  for (size_t i = 0; i < a.size(); ++i) EXPECT_NE(a[i].vertices, c[i].vertices) << a[i].name;
  // Each feature switched alone changes its own mesh only.
  const ForestOptions plain = [&] {
    ForestOptions p = f;
    p.max_branches_per_tree = 0;
    p.low_crowns = false;
    p.bushes_per_m2 = 0.0;
    return p;
  }();
  const auto base = MakeForestMeshes(plain);
  ASSERT_EQ(base.size(), 3u);
  EXPECT_TRUE(SameMesh(base[0], a[0]));
  EXPECT_TRUE(SameMesh(base[1], a[1]));  // the trunks do not move for their branches or crowns
  ForestOptions only_branches = plain;
  only_branches.max_branches_per_tree = 4;
  const auto ob = MakeForestMeshes(only_branches);
  ASSERT_EQ(ob.size(), 4u);
  EXPECT_TRUE(SameMesh(ob[2], base[2]));  // crowns as without branches
  EXPECT_TRUE(SameMesh(ob[3], a[3]));     // and the branches as with lowered crowns and bushes
  ForestOptions only_bushes = plain;
  only_bushes.bushes_per_m2 = 0.02;
  const auto obu = MakeForestMeshes(only_bushes);
  ASSERT_EQ(obu.size(), 4u);
  EXPECT_EQ(obu[3].name, "bushes");
  EXPECT_TRUE(SameMesh(obu[3], a[4]));
}

TEST(SceneGeneratorsTest, BranchesGrowFromTheTrunksInTheirBand) {
  const ForestOptions f = FeatureForest();
  const auto meshes = MakeForestMeshes(f);
  const std::vector<Prism> trunks = Prisms(*Find(meshes, "trunks"));
  const std::vector<Prism> branches = Prisms(*Find(meshes, "branches"));
  ASSERT_GT(trunks.size(), 100u);
  // 0..4 per tree, uniformly: 2 on average (none falls above 0.9 of its trunk here).
  EXPECT_NEAR(static_cast<double>(branches.size()) / trunks.size(), 2.0, 0.3);
  std::vector<int> per_trunk(trunks.size(), 0);
  double min_h = 1e9, max_h = -1e9;
  for (const Prism& b : branches) {
    // Its root lies on a trunk's axis.
    size_t best = 0;
    double best_d = 1e9;
    for (size_t t = 0; t < trunks.size(); ++t) {
      const double d = SegmentDistance(b.bottom, trunks[t].bottom, trunks[t].top);
      if (d < best_d) {
        best_d = d;
        best = t;
      }
    }
    ++per_trunk[best];
    const Prism& t = trunks[best];
    EXPECT_LT(best_d, 1e-4);
    // Height above the terrain at the tree's foot (the trunk starts 0.3 m below it).
    const double h = b.bottom.z() - (t.bottom.z() + 0.3);
    EXPECT_GE(h, f.branch_height_min_m - 1e-4);
    EXPECT_LE(h, f.branch_height_max_m + 1e-4);
    min_h = std::min(min_h, h);
    max_h = std::max(max_h, h);
    // Slightly rising, outwards, as long and thick as the options say.
    const Eigen::Vector3d d = b.top - b.bottom;
    const double rise = std::asin(d.normalized().z()) * 180 / kPi;
    EXPECT_GE(rise, 5.0 - 1e-3);
    EXPECT_LE(rise, 25.0 + 1e-3);
    const double s = (b.bottom - t.bottom).norm() / (t.top - t.bottom).norm();
    const double r_trunk = t.r_bottom + (t.r_top - t.r_bottom) * s;
    EXPECT_GE(d.norm() - r_trunk, f.branch_length_min_m - 1e-3);
    EXPECT_LE(d.norm() - r_trunk, f.branch_length_max_m + 1e-3);
    EXPECT_LE(b.r_bottom, f.branch_radius_max_m + 1e-5);
    EXPECT_LE(b.r_bottom, 0.8 * r_trunk + 1e-5);
    EXPECT_NEAR(b.r_top, 0.3 * b.r_bottom, 1e-5);
  }
  EXPECT_LT(min_h, 1.2);
  EXPECT_GT(max_h, 2.6);
  EXPECT_EQ(*std::max_element(per_trunk.begin(), per_trunk.end()), 4);
  EXPECT_EQ(*std::min_element(per_trunk.begin(), per_trunk.end()), 0);
  // Some trunks lean enough to matter at branch height: > 10 deg (0.5 m over 3 m).
  int leaning = 0;
  for (const Prism& t : trunks) leaning += std::acos((t.top - t.bottom).normalized().z()) > 10 * kPi / 180;
  EXPECT_GT(leaning, static_cast<int>(trunks.size()) / 5);
}

TEST(SceneGeneratorsTest, LoweredCrownsHangIntoFlightAltitude) {
  ForestOptions f = FeatureForest();
  for (const bool low : {false, true}) {
    f.low_crowns = low;
    const auto meshes = MakeForestMeshes(f);
    const std::vector<Prism> trunks = Prisms(*Find(meshes, "trunks"));
    const TriangleMesh& crowns = *Find(meshes, "crowns");
    const auto ranges = Crowns(crowns);
    ASSERT_EQ(ranges.size(), trunks.size());
    int below_2_5 = 0;
    double lowest = 1e9;
    for (size_t k = 0; k < ranges.size(); ++k) {
      double z = 1e9;
      for (int v = ranges[k].first; v < ranges[k].second; ++v) z = std::min(z, V(crowns, v).z());
      const double above_foot = z - (trunks[k].bottom.z() + 0.3);
      lowest = std::min(lowest, above_foot);
      below_2_5 += above_foot < 2.5;
    }
    const double share = static_cast<double>(below_2_5) / ranges.size();
    if (low) {
      // Every crown's lowest point is at least crown_base_min_m above the foot's terrain, and a
      // good share comes down to flight altitude.
      EXPECT_GE(lowest, f.crown_base_min_m - 1e-4);
      EXPECT_LT(lowest, f.crown_base_min_m + 0.2);
      EXPECT_GT(share, 0.33);
    } else {
      EXPECT_LT(share, 0.25);  // by default crowns start at 0.2-0.6 of their tree's height
    }
  }
}

TEST(SceneGeneratorsTest, BushesSitOnTheTerrain) {
  ForestOptions f = FeatureForest();
  f.bushes_per_m2 = 0.05;
  const auto meshes = MakeForestMeshes(f);
  const TriangleMesh& bushes = *Find(meshes, "bushes");
  ASSERT_EQ(bushes.num_vertices() % 26, 0);  // an ellipsoid: bottom, 3 rings of 8, top
  const int n = bushes.num_vertices() / 26;
  EXPECT_NEAR(n, 0.05 * 1600, 0.1 * 0.05 * 1600 + 2);
  double min_r = 1e9, max_r = 0, min_h = 1e9, max_h = 0;
  for (int b = 0; b < n; ++b) {
    const Eigen::Vector3d bottom = V(bushes, 26 * b), top = V(bushes, 26 * b + 25);
    EXPECT_NEAR(bottom.z(), ForestTerrainHeight(f, bottom.x(), bottom.y()) - 0.05, 1e-5);
    const double r = (V(bushes, 26 * b + 1 + 8) - bottom).head<2>().norm();  // the equator
    min_r = std::min(min_r, r);
    max_r = std::max(max_r, r);
    min_h = std::min(min_h, top.z() - bottom.z());
    max_h = std::max(max_h, top.z() - bottom.z());
  }
  EXPECT_GE(min_r, 0.4 - 1e-5);
  EXPECT_LE(max_r, 1.0 + 1e-5);
  EXPECT_GT(max_r - min_r, 0.3);
  EXPECT_GE(min_h, 0.5 - 1e-5);
  EXPECT_LE(max_h, 1.3 + 1e-5);
  EXPECT_GT(max_h - min_h, 0.4);
  // And the scene's rays see them: down from 3 m above a bush's centre, the bush comes first.
  const Scene scene = MakeForest(f);
  int seen = 0;
  for (int b = 0; b < n; ++b) {
    const Eigen::Vector3d c = V(bushes, 26 * b);
    const auto hit = scene.CastRay(c + Eigen::Vector3d(0, 0, 3.0), -Eigen::Vector3d::UnitZ());
    seen += hit && (scene.mesh(hit->mesh).name == "bushes" || scene.mesh(hit->mesh).name == "crowns" ||
                    scene.mesh(hit->mesh).name == "branches");
  }
  EXPECT_EQ(seen, n);
}

TEST(SceneGeneratorsTest, TheClearingIsFreeOfTheNewFeatures) {
  ForestOptions f = FeatureForest();
  f.density_trees_per_m2 = 0.3;
  f.bushes_per_m2 = 0.2;
  f.clear_x_m = 20.0;
  f.clear_y_m = 20.0;
  const Eigen::Vector2d c(f.clear_x_m, f.clear_y_m);
  // Without the clearing, its disc holds branches and bushes.
  auto count_in = [&](const TriangleMesh& m, double radius) {
    int n = 0;
    for (const auto& t : m.triangles) {
      for (int e = 0; e < 3; ++e) {
        const Eigen::Vector2d a = V(m, t[e]).head<2>(), b = V(m, t[(e + 1) % 3]).head<2>();
        const Eigen::Vector2d d = b - a;
        const double s = d.squaredNorm() > 0 ? std::clamp((c - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
        n += (a + s * d - c).norm() < radius;
      }
    }
    return n;
  };
  const auto open = MakeForestMeshes(f);
  EXPECT_GT(count_in(*Find(open, "branches"), 5.0), 0);
  EXPECT_GT(count_in(*Find(open, "bushes"), 5.0), 0);
  f.clearing_radius_m = 5.0;
  const auto cleared = MakeForestMeshes(f);
  EXPECT_EQ(count_in(*Find(cleared, "branches"), 5.0), 0);
  EXPECT_EQ(count_in(*Find(cleared, "bushes"), 5.0), 0);
  for (const Prism& t : Prisms(*Find(cleared, "trunks"))) EXPECT_GE((t.bottom.head<2>() - c).norm(), 5.0 - 1e-5);
  // Lowering leaves the clearing alone: every crown vertex over it is one of the default crowns'.
  f.low_crowns = false;
  const auto defaults = MakeForestMeshes(f);
  std::set<std::tuple<float, float, float>> default_crowns;
  for (const Eigen::Vector3f& v : Find(defaults, "crowns")->vertices) default_crowns.emplace(v.x(), v.y(), v.z());
  const TriangleMesh& crowns = *Find(cleared, "crowns");
  for (const Eigen::Vector3f& v : crowns.vertices) {
    if ((v.head<2>().cast<double>() - c).norm() >= 5.0) continue;
    EXPECT_EQ(default_crowns.count({v.x(), v.y(), v.z()}), 1u) << v.transpose();
  }
  EXPECT_NE(crowns.vertices, Find(defaults, "crowns")->vertices);  // elsewhere they were lowered
}

TEST(SceneGeneratorsTest, BeamsAndPipesHangUnderTheCeilingAboveFlightHeight) {
  GarageOptions g;
  const auto plain = MakeGarageMeshes(g);
  g.beams = true;
  g.pipes = 6;
  const auto meshes = MakeGarageMeshes(g);
  // The rest of the garage is unchanged, the two meshes come last.
  ASSERT_EQ(meshes.size(), plain.size() + 2);
  for (size_t i = 0; i < plain.size(); ++i) EXPECT_TRUE(SameMesh(meshes[i], plain[i])) << plain[i].name;
  const TriangleMesh* beams = Find(meshes, "beams");
  const TriangleMesh* pipes = Find(meshes, "pipes");
  ASSERT_TRUE(beams && pipes);
  for (const TriangleMesh* m : {beams, pipes}) {
    ASSERT_GT(m->num_vertices(), 0);
    for (const Eigen::Vector3f& v : m->vertices) {
      EXPECT_LE(v.z(), g.ceiling_height_m + 1e-5) << m->name;
      EXPECT_GE(v.z(), 1.8) << m->name;
    }
  }
  double beam_min = 1e9;
  for (const Eigen::Vector3f& v : beams->vertices) beam_min = std::min(beam_min, static_cast<double>(v.z()));
  EXPECT_NEAR(beam_min, g.ceiling_height_m - g.beam_depth_m, 1e-5);
  const std::vector<Prism> pipe_axes = Prisms(*pipes);
  ASSERT_EQ(pipe_axes.size(), 6u);
  for (const Prism& p : pipe_axes) {
    EXPECT_NEAR(p.top.x(), g.length_m, 1e-4);  // along x to the east wall
    EXPECT_NEAR(p.bottom.y(), p.top.y(), 1e-5);
    const double hang = g.ceiling_height_m - p.bottom.z();
    EXPECT_GE(hang, 0.2 - 1e-5);
    EXPECT_LE(hang, 0.5 + 1e-5);
    EXPECT_GE(p.r_bottom, 0.1 - 1e-5);
    EXPECT_LE(p.r_bottom, 0.2 + 1e-5);
    for (double line : {5.0, 15.0, 25.0}) EXPECT_GE(std::abs(p.bottom.y() - line), 0.3 + p.r_bottom + 0.1 - 1e-4);
  }
  const Scene garage = MakeGarage(g);
  // Up from an aisle under a beam's line the beam comes first; along the aisle at flight height
  // the east wall, as without them.
  const auto up = garage.CastRay({16.0, 7.5, 1.4}, Eigen::Vector3d::UnitZ());
  ASSERT_TRUE(up);
  EXPECT_EQ(garage.mesh(up->mesh).name, "beams");
  EXPECT_NEAR(up->point_W.z(), g.ceiling_height_m - g.beam_depth_m, 1e-5);
  const auto east = garage.CastRay({0.5, 7.5, 1.4}, Eigen::Vector3d::UnitX());
  ASSERT_TRUE(east);
  EXPECT_EQ(garage.mesh(east->mesh).name, "walls");
  // The ramp's opening stays open.
  EXPECT_FALSE(garage.CastRay({1.0, 15.0, 2.55}, Eigen::Vector3d::UnitZ()).has_value());
}

/// The longest run of y in [y0, y1] (steps of 2 cm) where a ray along x across [x - 1.5,
/// x + 1.5] at z meets nothing: the widest gap a vehicle at that height could pass through.
double WidestGap(const Scene& scene, double x, double y0, double y1, double z) {
  double widest = 0.0, run = 0.0;
  for (double y = y0; y <= y1; y += 0.02) {
    const bool hit = scene.CastRay({x - 1.5, y, z}, Eigen::Vector3d::UnitX(), 0.0, 3.0).has_value();
    run = hit ? 0.0 : run + 0.02;
    widest = std::max(widest, run);
  }
  return widest;
}

TEST(SceneGeneratorsTest, ABlockedAisleIsClosedAtFlightHeight) {
  for (const double occupancy : {0.0, 0.6}) {
    GarageOptions g;
    g.car_occupancy = occupancy;
    const auto plain = MakeGarageMeshes(g);
    for (const GarageAisle aisle : {GarageAisle::kSouth, GarageAisle::kNorth}) {
      g.blocked_aisle = aisle;
      const auto meshes = MakeGarageMeshes(g);
      // The vans: cars taller than any parked one (<= 1.53 m), under the pipes.
      std::vector<Eigen::AlignedBox3d> vans;
      for (const TriangleMesh& m : meshes) {
        if (m.name.rfind("car_", 0) != 0) continue;
        Eigen::AlignedBox3d box;
        for (const Eigen::Vector3f& v : m.vertices) box.extend(v.cast<double>());
        if (box.max().z() > 1.6) {
          vans.push_back(box);
          EXPECT_LE(box.max().z(), 1.85 + 1e-5);
        } else {
          // Every other car is one of the unblocked garage's.
          bool found = false;
          for (const TriangleMesh& p : plain) found = found || (p.vertices == m.vertices);
          EXPECT_TRUE(found) << m.name;
        }
      }
      ASSERT_EQ(vans.size(), 3u);  // the two bays beside the aisle and the aisle
      const double x = vans[0].center().x();
      for (const auto& v : vans) EXPECT_NEAR(v.center().x(), x, 1e-5);
      EXPECT_NEAR(x, 19.05, 1e-5);  // the free bay nearest 20 m (the one at 16 m holds a pillar)
      const Scene scene = MakeGarage(g);
      const double yc = g.width_m / 2;
      const bool south = aisle == GarageAisle::kSouth;
      // From the wall to the centre line on the blocked side no gap is wider than 0.35 m at
      // 1.4 m (nor at 1.0 m, the other flight height of the tests); the other aisle is open.
      for (const double z : {1.0, 1.4}) {
        const double blocked = south ? WidestGap(scene, x, 0.01, yc - 0.01, z)
                                     : WidestGap(scene, x, yc + 0.01, g.width_m - 0.01, z);
        EXPECT_LE(blocked, 0.35) << occupancy << " " << z;
        const double other = south ? WidestGap(scene, x, yc + 5.0, yc + 10.0, z) : WidestGap(scene, x, 5.0, 10.0, z);
        EXPECT_GT(other, 4.0) << occupancy << " " << z;
      }
    }
    // Unblocked, the same check sees the aisle's gap.
    g.blocked_aisle = GarageAisle::kNone;
    EXPECT_GT(WidestGap(MakeGarage(g), 19.05, 5.0, 10.0, 1.4), 4.0);
  }
}

TEST(SceneGeneratorsTest, NewOptionsAreCheckedByName) {
  ForestOptions f;
  f.max_branches_per_tree = 9;
  EXPECT_MESSAGE(MakeForestMeshes(f), "max_branches_per_tree", "[0, 8]");
  f = ForestOptions{};
  f.max_branches_per_tree = 2;
  f.branch_length_max_m = 0.5;
  EXPECT_MESSAGE(MakeForestMeshes(f), "branch_length_max_m");
  f = ForestOptions{};
  f.bushes_per_m2 = 2.0;
  EXPECT_MESSAGE(MakeForestMeshes(f), "bushes_per_m2");
  f = ForestOptions{};
  f.low_crowns = true;
  f.crown_base_min_m = -1.0;
  EXPECT_MESSAGE(MakeForestMeshes(f), "crown_base_min_m");
  GarageOptions g;
  g.beams = true;
  g.beam_depth_m = 2.0;
  EXPECT_MESSAGE(MakeGarageMeshes(g), "beam_depth_m");
  g = GarageOptions{};
  g.pipes = -1;
  EXPECT_MESSAGE(MakeGarageMeshes(g), "pipes");
  g = GarageOptions{};
  g.blocked_aisle = GarageAisle::kNorth;
  g.blocked_aisle_x_m = 100.0;
  EXPECT_MESSAGE(MakeGarageMeshes(g), "blocked_aisle_x_m", "[0, length_m]");
}

}  // namespace
}  // namespace spinner::physics
