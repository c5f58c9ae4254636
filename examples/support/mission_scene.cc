#include "examples/support/mission_scene.h"

#include <stdexcept>

namespace spinner::examples {
namespace {

using study::Between;
using study::NonNegative;
using study::Positive;

constexpr const char* kYaml = R"(scene:
  name: garage                   # garage | forest
  seed: 1                        # the generator's
  density_trees_per_m2: 0.1      # forest
  occupancy: 0.6                 # garage: the fraction of bays with a parked car
  forest:
    max_lean_deg: 15.0
    branches: 4                  # low branches per tree, at most (0: none)
    bushes_per_m2: 0.02
    low_crowns: true             # crowns start crown_base_min_m..crown_base_max_m above the terrain
    crown_base_min_m: 1.5
    crown_base_max_m: 4.0
    clearing_radius_m: 3.0       # around the mission's start
  garage:
    beams: true
    pipes: 4
    blocked_aisle: none          # none | south | north
    blocked_aisle_x_m: 20.0
)";

}  // namespace

void SceneConfig::Serialize(study::Archive* archive) {
  study::Archive s = archive->Sub("scene");
  s.Visit("name", &name, study::OneOf({"garage", "forest"}));
  s.Visit("seed", &seed, Between(0, 1e9));
  s.Visit("density_trees_per_m2", &density_trees_per_m2, NonNegative(4.0));
  s.Visit("occupancy", &occupancy, Between(0.0, 1.0));
  s.Visit("forest.max_lean_deg", &max_lean_deg, Between(0.0, 40.0));
  s.Visit("forest.branches", &branches, Between(0, 8));
  s.Visit("forest.bushes_per_m2", &bushes_per_m2, NonNegative(1.0));
  s.Visit("forest.low_crowns", &low_crowns);
  s.Visit("forest.crown_base_min_m", &crown_base_min_m, Positive(20.0));
  s.Visit("forest.crown_base_max_m", &crown_base_max_m, Positive(40.0));
  s.Require({"forest.crown_base_max_m", "forest.crown_base_min_m"}, crown_base_max_m >= crown_base_min_m,
            "crown_base_max_m must be >= crown_base_min_m");
  s.Visit("forest.clearing_radius_m", &clearing_radius_m, NonNegative(20.0));
  s.Visit("garage.beams", &beams);
  s.Visit("garage.pipes", &pipes, Between(0, 50));
  s.Visit("garage.blocked_aisle", &blocked_aisle, study::OneOf({"none", "south", "north"}));
  s.Visit("garage.blocked_aisle_x_m", &blocked_aisle_x_m, Between(0.0, 40.0));
}

std::string_view SceneConfigYaml() { return kYaml; }

physics::GarageOptions GarageOptionsOf(const SceneConfig& c) {
  physics::GarageOptions g;
  g.seed = static_cast<std::uint64_t>(c.seed);
  g.car_occupancy = c.occupancy;
  g.beams = c.beams;
  g.pipes = c.pipes;
  if (c.blocked_aisle == "none") {
    g.blocked_aisle = physics::GarageAisle::kNone;
  } else if (c.blocked_aisle == "south") {
    g.blocked_aisle = physics::GarageAisle::kSouth;
  } else if (c.blocked_aisle == "north") {
    g.blocked_aisle = physics::GarageAisle::kNorth;
  } else {
    throw std::invalid_argument("GarageOptionsOf: unknown scene.garage.blocked_aisle '" + c.blocked_aisle +
                                "' (none, south or north)");
  }
  g.blocked_aisle_x_m = c.blocked_aisle_x_m;
  return g;
}

physics::ForestOptions ForestOptionsOf(const SceneConfig& c, const Eigen::Vector2d& clearing_xy) {
  physics::ForestOptions f;
  f.seed = static_cast<std::uint64_t>(c.seed);
  f.density_trees_per_m2 = c.density_trees_per_m2;
  f.max_lean_deg = c.max_lean_deg;
  f.max_branches_per_tree = c.branches;
  f.bushes_per_m2 = c.bushes_per_m2;
  f.low_crowns = c.low_crowns;
  f.crown_base_min_m = c.crown_base_min_m;
  f.crown_base_max_m = c.crown_base_max_m;
  f.clearing_radius_m = c.clearing_radius_m;
  f.clear_x_m = clearing_xy.x();
  f.clear_y_m = clearing_xy.y();
  return f;
}

BuiltScene BuildScene(const SceneConfig& c, const Eigen::Vector2d& forest_clearing_xy) {
  BuiltScene b;
  b.name = c.name;
  if (c.name == "garage") {
    b.garage = GarageOptionsOf(c);
    b.scene = physics::MakeGarage(b.garage);
  } else if (c.name == "forest") {
    b.forest = ForestOptionsOf(c, forest_clearing_xy);
    b.scene = physics::MakeForest(b.forest);
  } else {
    throw std::invalid_argument("BuildScene: unknown scene.name '" + c.name + "' (garage or forest)");
  }
  return b;
}

}  // namespace spinner::examples
