#pragma once
/// @file
/// The world a mission flies in as a config section (study/archive.h): which procedural scene
/// (physics/scene_generators.h), its generator's seed, and what it holds that a narrow
/// vertical field of view misses -- the forest's low branches, bushes, lowered crowns and
/// leaning trunks, the garage's ceiling beams, pipes and a blocked aisle.
///
/// @code
///   scene:
///     name: garage                 garage | forest
///     seed: 1                      the generator's, [0, 1e9] (not the study's --seed)
///     density_trees_per_m2: 0.1    forest, [0, 4]
///     occupancy: 0.6               garage: the fraction of bays with a parked car, [0, 1]
///     forest:
///       max_lean_deg: 15.0         trunks lean uniformly up to this, [0, 40]
///       branches: 4                low branches per tree, at most, [0, 8] (0: none)
///       bushes_per_m2: 0.02        [0, 1] (0: none)
///       low_crowns: true           crowns start crown_base_min_m..crown_base_max_m up
///       crown_base_min_m: 1.5      (0, 20]
///       crown_base_max_m: 4.0      (0, 40], >= crown_base_min_m
///       clearing_radius_m: 3.0     around the given start, [0, 20] (0: none)
///     garage:
///       beams: true                a beam under the ceiling at every pillar line
///       pipes: 4                   pipes along x under the ceiling, [0, 50]
///       blocked_aisle: none        none | south | north: vans parked across it
///       blocked_aisle_x_m: 20.0    where, [0, 40] (the garage's length)
/// @endcode
/// Sizes not listed are the generators' defaults (garage 40 x 30 m, 2.6 m high, pillars every
/// 8 m; forest 60 x 60 m). Beams (0.4 m deep) and pipes (their lowest point >= 1.9 m) stay above
/// the garage route's 1.4 m; the blocked aisle is off, as the garage route flies both aisles.
/// Branches (0.8-3 m up), bushes and crowns from 1.5 m reach into the forest route's band
/// (1.2 m +- 0.8 m above the terrain, forest_route.h): with spinner-navigate's
/// forest_clearance_m = 0.9 about 70 % of this forest is blocked after inflation and
/// PlanForestRoute finds no way from its start (5, 30) to its goal (55, 30); with 0.7 m (the
/// vehicle's 0.19 m radius and 0.5 m) it does, ~1.3 x the straight line (seed 1; the tests).
/// For other seeds that goal may lie in an obstacle, as it may in the default forest.
///
/// Usage, in a study (spinner-navigate's `scene: garage` is to become this section):
/// @code
///   defaults: std::string(kStudyYaml) + std::string(examples::SceneConfigYaml())
///   struct NavigateConfig {
///     examples::SceneConfig scene;
///     void Serialize(study::Archive* a) { scene.Serialize(a); ... }
///   };
///   const examples::BuiltScene world = examples::BuildScene(c.scene, c.forest_start);
///   if (world.name == "forest") waypoints = PlanForestRoute(world.scene, world.forest, ...);
/// @endcode

#include <cstdint>
#include <string>
#include <string_view>

#include <Eigen/Core>

#include "spinner/physics/scene.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/study/archive.h"

namespace spinner::examples {

/// The `scene.*` keys of the file comment (defaults: SceneConfigYaml()).
struct SceneConfig {
  std::string name;
  int seed = 1;
  double density_trees_per_m2 = 0.1;
  double occupancy = 0.6;
  double max_lean_deg = 15.0;
  int branches = 4;
  double bushes_per_m2 = 0.02;
  bool low_crowns = true;
  double crown_base_min_m = 1.5, crown_base_max_m = 4.0;
  double clearing_radius_m = 3.0;
  bool beams = true;
  int pipes = 4;
  std::string blocked_aisle;  ///< "none", "south" or "north"
  double blocked_aisle_x_m = 20.0;

  /// `archive` reads a study's whole configuration (the keys under `scene`).
  void Serialize(study::Archive* archive);
};

/// The defaults of the file comment, a `scene:` section for a study's defaults.
std::string_view SceneConfigYaml();

/// The generators' options of `config`: the garage's, and the forest's with its clearing
/// centred at `clearing_xy` (W, m). @throws std::invalid_argument for an unknown blocked_aisle.
physics::GarageOptions GarageOptionsOf(const SceneConfig& config);
physics::ForestOptions ForestOptionsOf(const SceneConfig& config, const Eigen::Vector2d& clearing_xy);

/// A committed scene and the options that made it.
struct BuiltScene {
  std::string name;               ///< "garage" or "forest"
  physics::Scene scene;
  physics::GarageOptions garage;  ///< MakeGarage's options if name == "garage"
  physics::ForestOptions forest;  ///< MakeForest's if name == "forest" (for PlanForestRoute)
};

/// MakeGarage(GarageOptionsOf(config)) or MakeForest(ForestOptionsOf(config, forest_clearing_xy)).
/// @throws std::invalid_argument for an unknown scene name, or what the generator throws.
BuiltScene BuildScene(const SceneConfig& config, const Eigen::Vector2d& forest_clearing_xy);

}  // namespace spinner::examples
