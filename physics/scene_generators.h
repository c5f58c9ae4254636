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
/// What a narrow vertical field of view misses overhead and across (all off by
/// default): `beams` -- a beam (beam_width_m x beam_depth_m) under the ceiling
/// across the whole width at every pillar line, stopping at the ramp's opening;
/// `pipes` -- that many octagonal pipes along x, radius 0.1-0.2 m, their axes
/// 0.2-0.5 m below the ceiling, at seeded y (moved off the pillar lines; those
/// over the ramp start at its opening's east edge), passing through the beams as
/// through their web openings; `blocked_aisle` -- panel vans (single boxes up to
/// 1.85 m tall, so under the pipes and beams) parked across that aisle and in the
/// bay of each of its two rows beside it (replacing their cars), at the bay
/// nearest blocked_aisle_x_m that no pillar or the ramp takes: from the wall to the
/// centre line the gaps at heights of 0.2-1.7 m are 0.3 m (at the wall and the
/// centre line) and 0.2 m (between the vans), so a route must take the other aisle.
///
/// Forest. Uneven terrain z = TerrainHeight(x, y) (a sum of seeded plane
/// waves, on a triangulated grid), and trees on a jittered grid at
/// `density_trees_per_m2`: each a tapered octagonal trunk with a random lean,
/// and a crown that is either an ellipsoid (broadleaf) or a cone (conifer),
/// all sizes drawn from the ranges in the options.
///
/// Under the crowns (all off by default, so the default meshes are unchanged):
/// `max_branches_per_tree` -- per tree a seeded count in [0, max] of low
/// branches, each a tapered octagonal prism from a point of the trunk's axis at a
/// height in [branch_height_min_m, branch_height_max_m] above the terrain at the
/// tree's foot, outwards at a seeded azimuth, rising 5-25 deg, protruding
/// branch_length_* beyond the trunk's surface, radius branch_radius_* (at most
/// 0.8 of the trunk's there) tapering to 0.3 of it (mesh "branches"); `low_crowns`
/// -- each crown's lowest point drawn per tree in [crown_base_min_m,
/// min(crown_base_max_m, 0.6 height)] above the terrain at the foot, whatever the
/// tree's height (by default crowns start at 0.2-0.6 of it), the cone or
/// ellipsoid stretched from there to the tree's top, so crowns hang into flight
/// altitude (a tree lower than crown_base_min_m / 0.6 keeps its crown);
/// `bushes_per_m2` -- on their own jittered grid, low ellipsoids of radius
/// 0.4-1.0 m and height 0.5-1.3 m, sunk 5 cm into the terrain at their centre
/// (mesh "bushes"). The clearing keeps trunks (by their foot), branches and bushes
/// (all of them) and lowered crowns out; a crown that lowering would bring into
/// it keeps its default height (default crowns may overhang it, as before).
/// Every tree draws its extra numbers from its own counter-based stream (its grid
/// cell's), a fixed count of them whatever the options, so switching a feature
/// changes nothing else.

#include <cstdint>
#include <vector>

#include "spinner/physics/scene.h"

namespace spinner::physics {

/// The garage's two driving aisles: south (between the south wall's row and the
/// middle rows, y < width / 2) and north.
enum class GarageAisle { kNone, kSouth, kNorth };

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
  bool beams = false;               ///< a beam under the ceiling at every pillar line
  double beam_width_m = 0.3;        ///< along x
  double beam_depth_m = 0.4;        ///< below the ceiling, in (0, ceiling_height_m / 2]
  int pipes = 0;                    ///< pipes along x under the ceiling, in [0, 50]
  GarageAisle blocked_aisle = GarageAisle::kNone;  ///< vans parked across it
  double blocked_aisle_x_m = 20.0;  ///< where, in [0, length_m] (snapped to a free bay)
  float beam_reflectivity = 0.4f;
  float pipe_reflectivity = 0.55f;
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
  int max_branches_per_tree = 0;        ///< low branches, in [0, 8] (0: none, no "branches" mesh)
  double branch_height_min_m = 0.8;     ///< above the terrain at the tree's foot
  double branch_height_max_m = 3.0;
  double branch_length_min_m = 0.8;     ///< beyond the trunk's surface
  double branch_length_max_m = 2.5;
  double branch_radius_min_m = 0.03;    ///< at the trunk
  double branch_radius_max_m = 0.08;
  bool low_crowns = false;              ///< crown bases drawn per tree from crown_base_min_m up
  double crown_base_min_m = 1.5;        ///< above the terrain at the tree's foot
  double crown_base_max_m = 4.0;        ///< (at most 0.6 of the tree's height)
  double bushes_per_m2 = 0.0;           ///< mean bushes per square metre, in [0, 1] (0: no "bushes" mesh)
  float branch_reflectivity = 0.3f;
  float bush_reflectivity = 0.4f;
};

/// The garage's meshes (floor, ceiling, walls, pillars, ramp, one per car -- the
/// blocking vans are cars too, "car_<n>" after the parked ones -- then "beams" and
/// "pipes" if enabled).
/// Throws std::invalid_argument naming the option if the options are not
/// valid (non-positive sizes, occupancy outside [0, 1], a width too small
/// for the layout).
std::vector<TriangleMesh> MakeGarageMeshes(const GarageOptions& options);
/// A committed scene of MakeGarageMeshes(options).
Scene MakeGarage(const GarageOptions& options, BuildQuality quality = BuildQuality::kMedium);
/// Floor area (m^2) of the garage, length * width.
double GarageFloorArea(const GarageOptions& options);

/// The forest's meshes: "terrain", "trunks", "crowns", then "branches" if
/// max_branches_per_tree > 0 and "bushes" if bushes_per_m2 > 0. Throws
/// std::invalid_argument naming the option if the options are not valid.
std::vector<TriangleMesh> MakeForestMeshes(const ForestOptions& options);
Scene MakeForest(const ForestOptions& options, BuildQuality quality = BuildQuality::kMedium);
/// The terrain height z (m) at (x, y): exact on the mesh's vertices, and the
/// mesh interpolates it linearly between them.
double ForestTerrainHeight(const ForestOptions& options, double x_m, double y_m);
/// Number of trees MakeForestMeshes places.
int ForestTreeCount(const ForestOptions& options);

}  // namespace spinner::physics
