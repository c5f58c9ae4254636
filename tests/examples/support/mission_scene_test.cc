#include "examples/support/mission_scene.h"

#include <gtest/gtest.h>

#include <set>
#include <stdexcept>
#include <string>

#include "examples/support/forest_route.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::examples {
namespace {

study::Config Defaults() { return study::Config::FromDefaults(SceneConfigYaml()); }

std::set<std::string> MeshNames(const physics::Scene& scene) {
  std::set<std::string> names;
  for (int m = 0; m < scene.num_meshes(); ++m) {
    const std::string& n = scene.mesh(m).name;
    names.insert(n.rfind("car_", 0) == 0 ? "car" : n);
  }
  return names;
}

TEST(MissionSceneTest, ReadsItsKeys) {
  const SceneConfig d = study::Read<SceneConfig>(Defaults());  // Read: every key has its range
  EXPECT_EQ(d.name, "garage");
  EXPECT_EQ(d.seed, 1);
  EXPECT_TRUE(d.beams);
  EXPECT_EQ(d.pipes, 4);
  EXPECT_EQ(d.blocked_aisle, "none");
  EXPECT_EQ(d.branches, 4);
  EXPECT_TRUE(d.low_crowns);

  study::Config c = Defaults();
  c.Set("scene.name", "forest");
  c.Set("scene.seed", "7");
  c.Set("scene.density_trees_per_m2", "0.05");
  c.Set("scene.occupancy", "0.3");
  c.Set("scene.forest.max_lean_deg", "20.0");
  c.Set("scene.forest.branches", "2");
  c.Set("scene.forest.bushes_per_m2", "0.1");
  c.Set("scene.forest.low_crowns", "false");
  c.Set("scene.forest.crown_base_min_m", "2.0");
  c.Set("scene.forest.crown_base_max_m", "5.0");
  c.Set("scene.forest.clearing_radius_m", "4.0");
  c.Set("scene.garage.beams", "false");
  c.Set("scene.garage.pipes", "0");
  c.Set("scene.garage.blocked_aisle", "north");
  c.Set("scene.garage.blocked_aisle_x_m", "30.0");
  const SceneConfig s = study::Read<SceneConfig>(c);
  const physics::ForestOptions f = ForestOptionsOf(s, {5.0, 30.0});
  EXPECT_EQ(s.name, "forest");
  EXPECT_EQ(f.seed, 7u);
  EXPECT_EQ(f.density_trees_per_m2, 0.05);
  EXPECT_EQ(f.max_lean_deg, 20.0);
  EXPECT_EQ(f.max_branches_per_tree, 2);
  EXPECT_EQ(f.bushes_per_m2, 0.1);
  EXPECT_FALSE(f.low_crowns);
  EXPECT_EQ(f.crown_base_min_m, 2.0);
  EXPECT_EQ(f.crown_base_max_m, 5.0);
  EXPECT_EQ(f.clearing_radius_m, 4.0);
  EXPECT_EQ(f.clear_x_m, 5.0);
  EXPECT_EQ(f.clear_y_m, 30.0);
  const physics::GarageOptions g = GarageOptionsOf(s);
  EXPECT_EQ(g.seed, 7u);
  EXPECT_EQ(g.car_occupancy, 0.3);
  EXPECT_FALSE(g.beams);
  EXPECT_EQ(g.pipes, 0);
  EXPECT_EQ(g.blocked_aisle, physics::GarageAisle::kNorth);
  EXPECT_EQ(g.blocked_aisle_x_m, 30.0);
}

TEST(MissionSceneTest, ABadValueNamesItsKey) {
  const auto message = [](const std::string& key, const std::string& value) {
    study::Config c = Defaults();
    c.Set(key, value);
    return ::spinner::testing::MessageOf([&] { study::Read<SceneConfig>(c); });
  };
  for (const auto& [key, value] : std::initializer_list<std::pair<std::string, std::string>>{
           {"scene.name", "moon"},
           {"scene.forest.branches", "9"},
           {"scene.forest.bushes_per_m2", "-0.1"},
           {"scene.density_trees_per_m2", "5.0"},
           {"scene.occupancy", "1.5"},
           {"scene.garage.blocked_aisle", "east"},
           {"scene.garage.pipes", "51"},
           {"scene.forest.crown_base_max_m", "1.0"}}) {
    const std::string m = message(key, value);
    EXPECT_NE(m.find("'" + key + "'"), std::string::npos) << key << ": " << m;
  }
  EXPECT_NE(message("scene.forest.crown_base_max_m", "1.0").find("crown_base_max_m must be >= crown_base_min_m"),
            std::string::npos);
  SceneConfig bad = study::Read<SceneConfig>(Defaults());
  bad.name = "moon";
  EXPECT_MESSAGE(BuildScene(bad, {5.0, 30.0}), "scene.name", "'moon'");
}

TEST(MissionSceneTest, BuildsTheGarageWithWhatItHolds) {
  study::Config c = Defaults();
  const BuiltScene plain = BuildScene(study::Read<SceneConfig>(c), {0.0, 0.0});
  EXPECT_EQ(plain.name, "garage");
  EXPECT_EQ(MeshNames(plain.scene),
            (std::set<std::string>{"floor", "ceiling", "walls", "pillars", "ramp", "car", "beams", "pipes"}));
  EXPECT_EQ(plain.garage.pipes, 4);
  // The garage route's aisles stay open at 1.4 m: along each, a ray meets the east wall.
  for (const double y : {7.5, 22.5}) {
    const auto hit = plain.scene.CastRay({0.5, y, 1.4}, Eigen::Vector3d::UnitX());
    ASSERT_TRUE(hit);
    EXPECT_EQ(plain.scene.mesh(hit->mesh).name, "walls") << y;
  }
  c.Set("scene.garage.blocked_aisle", "south");
  const BuiltScene blocked = BuildScene(study::Read<SceneConfig>(c), {0.0, 0.0});
  EXPECT_EQ(blocked.garage.blocked_aisle, physics::GarageAisle::kSouth);
  const auto south = blocked.scene.CastRay({0.5, 7.5, 1.4}, Eigen::Vector3d::UnitX());
  ASSERT_TRUE(south);
  EXPECT_LT(south->distance_m, 20.0);  // a van across the aisle at x ~ 19 m
  EXPECT_EQ(blocked.scene.mesh(south->mesh).name.rfind("car_", 0), 0u);
  EXPECT_EQ(blocked.scene.mesh(blocked.scene.CastRay({0.5, 22.5, 1.4}, Eigen::Vector3d::UnitX())->mesh).name, "walls");
}

TEST(MissionSceneTest, BuildsAForestThatARouteCrosses) {
  study::Config c = Defaults();
  c.Set("scene.name", "forest");
  const SceneConfig s = study::Read<SceneConfig>(c);
  const Eigen::Vector2d start(5.0, 30.0), goal(55.0, 30.0);  // spinner-navigate's
  const BuiltScene world = BuildScene(s, start);
  EXPECT_EQ(world.name, "forest");
  EXPECT_EQ(MeshNames(world.scene), (std::set<std::string>{"terrain", "trunks", "crowns", "branches", "bushes"}));
  EXPECT_EQ(world.forest.clear_x_m, 5.0);
  EXPECT_EQ(world.forest.clearing_radius_m, 3.0);
  // spinner-navigate's forest route, 1.2 m above the terrain, finds its way with 0.7 m of
  // clearance (the vehicle's 0.19 m and 0.5 m); at its 0.9 m ~70 % of this forest is blocked
  // after inflation, and there is none.
  ForestRouteOptions route;
  route.altitude_m = 1.2;
  route.clearance_m = 0.7;
  const Eigen::Matrix3Xd waypoints = PlanForestRoute(world.scene, world.forest, start, goal, route);
  EXPECT_GE(waypoints.cols(), 2);
  EXPECT_LE(PathLength(waypoints), 1.5 * (goal - start).norm());
}

}  // namespace
}  // namespace spinner::examples
