#pragma once
/// @file
/// Procedural worlds for the LiDAR: an underground parking garage and a forest.
///
/// Both are deterministic functions of their options: the same options (seed
/// included) give the same meshes bit for bit on every run and platform (the
/// random numbers come from a counter-based generator, not from <random>'s
/// implementation-defined distributions).
///
/// Garage (the paper's Section IV-C: "an underground parking lot of over
/// 1000 m^2"). W has its origin at a floor corner, x along the length, y along
/// the width, z up; floor at z = 0, ceiling at ceiling_height_m. Layout along y:
/// a row of perpendicular parking bays against each long wall (bay depth
/// 5 m), a double row in the middle, and two driving aisles between them;
/// pillars stand on a grid at the bay fronts and on the centre line, every
/// pillar_spacing_m along x. Cars (a body box and a cabin box, size, position,
/// heading and paint reflectivity jittered) occupy a seeded fraction of the
/// bays. A ramp rises along the west wall through an opening in the ceiling,
/// with a parapet on each side. Surfaces are single quads where possible, so
/// the garage is a few thousand triangles.
///
/// Forest. Uneven terrain z = TerrainHeight(x, y) (a sum of seeded plane
/// waves, on a triangulated grid), and trees on a jittered grid at
/// `density_trees_per_m2`: each a tapered octagonal trunk with a random lean,
/// and a crown that is either an ellipsoid (broadleaf) or a cone (conifer),
/// all sizes drawn from the ranges in the options.

#include <cstdint>
#include <vector>

#include "spinner/physics/scene.h"

namespace spinner::physics {

struct GarageOptions {
  double length_m = 40.0;           ///< x extent
  double width_m = 30.0;            ///< y extent (>= 2 * 5 m bays + aisles; see the layout)
  double ceiling_height_m = 2.6;
  double pillar_spacing_m = 8.0;    ///< along x
  double pillar_width_m = 0.6;      ///< square section
  double bay_width_m = 2.5;
  double car_occupancy = 0.6;       ///< fraction of bays with a car, in [0, 1]
  bool ramp = true;
  double ramp_length_m = 12.0;      ///< along x, from the west wall
  double ramp_width_m = 4.0;
  float floor_reflectivity = 0.25f;
  float ceiling_reflectivity = 0.35f;
  float wall_reflectivity = 0.45f;
  float pillar_reflectivity = 0.5f;
  std::uint64_t seed = 1;
};

struct ForestOptions {
  double size_x_m = 60.0;
  double size_y_m = 60.0;
  double density_trees_per_m2 = 0.1;     ///< mean trees per square metre
  double terrain_amplitude_m = 0.8;      ///< of the height field (sum of waves)
  double terrain_wavelength_m = 18.0;    ///< dominant wavelength
  double terrain_cell_m = 1.0;           ///< grid spacing of the terrain mesh
  double tree_height_min_m = 6.0;
  double tree_height_max_m = 18.0;
  double trunk_radius_min_m = 0.08;
  double trunk_radius_max_m = 0.3;
  double max_lean_deg = 10.0;
  double conifer_fraction = 0.5;
  /// Trees keep this distance from the point (clear_x_m, clear_y_m), so a
  /// vehicle can start there (0 disables).
  double clearing_radius_m = 0.0;
  double clear_x_m = 0.0;
  double clear_y_m = 0.0;
  float terrain_reflectivity = 0.25f;
  float trunk_reflectivity = 0.3f;
  float crown_reflectivity = 0.45f;
  std::uint64_t seed = 1;
};

/// The garage's meshes (floor, ceiling, walls, pillars, ramp, one per car).
/// Throws std::invalid_argument naming the option if the options are not
/// valid (non-positive sizes, occupancy outside [0, 1], a width too small
/// for the layout).
std::vector<TriangleMesh> MakeGarageMeshes(const GarageOptions& options);
/// A committed scene of MakeGarageMeshes(options).
Scene MakeGarage(const GarageOptions& options, BuildQuality quality = BuildQuality::kMedium);
/// Floor area (m^2) of the garage, length * width.
double GarageFloorArea(const GarageOptions& options);

/// The forest's meshes: "terrain", "trunks", "crowns".
std::vector<TriangleMesh> MakeForestMeshes(const ForestOptions& options);
Scene MakeForest(const ForestOptions& options, BuildQuality quality = BuildQuality::kMedium);
/// The terrain height z (m) at (x, y): exact on the mesh's vertices, and the
/// mesh interpolates it linearly between them.
double ForestTerrainHeight(const ForestOptions& options, double x_m, double y_m);
/// Number of trees MakeForestMeshes places.
int ForestTreeCount(const ForestOptions& options);

}  // namespace spinner::physics
