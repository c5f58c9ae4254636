#pragma once
/// @file
/// Scene: a static world of triangle meshes, and ray casting into it.
///
/// A Scene is built in two phases: AddMesh() any number of TriangleMeshes,
/// then Commit() once, which builds Embree's bounding-volume hierarchy over
/// all triangles (one BVH for the whole scene). A committed scene is
/// immutable and every query is const and thread-safe.
///
/// Queries, all in the world frame W (m):
///  - CastRay: the closest hit along origin + t dir, t in [t_min, t_max]
///    (Embree, single precision: distances good to ~1e-6 relative);
///  - CastRays: the same for n rays given as float arrays, the Lidar's hot
///    loop (one rtcIntersect1 per ray, no allocation);
///  - CastRayExact: the same answer by brute force in double precision over
///    every triangle (Moller-Trumbore), O(triangles); for tests, which
///    compare the fast path with it and with analytic geometry;
///  - SurfaceVoxels: the voxels a surface passes through (for coverage).
///
/// Embree stays in scene.cc (a handle/implementation split: no public header
/// sees Embree's types); physics/scene_embree_internal.h gives .cc files that need raw
/// Embree (the Lidar benchmark's bare loop) the RTCScene.
///
/// Mesh conventions: triangles list vertex indices counter-clockwise seen
/// from the side the surface faces (the normal n = (v1 - v0) x (v2 - v0));
/// rays hit both sides. `reflectivity` is the diffuse (Lambertian)
/// reflectivity at the LiDAR's wavelength, in [0, 1].

#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace spinner::physics {

struct TriangleMesh {
  std::string name;
  std::vector<Eigen::Vector3f> vertices;   ///< m, W
  std::vector<Eigen::Vector3i> triangles;  ///< indices into vertices
  float reflectivity = 0.2f;               ///< diffuse, in [0, 1]

  int num_vertices() const { return static_cast<int>(vertices.size()); }
  int num_triangles() const { return static_cast<int>(triangles.size()); }
  /// Adds another mesh's triangles (its reflectivity is ignored).
  void Append(const TriangleMesh& other);
  /// Sum of the triangles' areas (m^2).
  double CalcSurfaceArea() const;
};

/// The closest intersection of a ray with a scene.
struct RayHit {
  double distance_m = 0.0;   ///< t at the hit (m, for a unit direction)
  Eigen::Vector3d point_W;   ///< origin + t dir
  Eigen::Vector3d normal_W;  ///< unit geometric normal, facing the ray's origin
  int mesh = -1;             ///< index of the mesh in the scene
  int triangle = -1;         ///< index of the triangle in its mesh
  float reflectivity = 0.0f; ///< the mesh's
};

/// n rays for Scene::CastRays, structure of arrays (each pointer to n floats):
/// origins and unit directions, W.
struct RayBatch {
  const float* ox;
  const float* oy;
  const float* oz;
  const float* dx;
  const float* dy;
  const float* dz;
};

/// One ray's answer from Scene::CastRays. A miss has t = +inf and mesh = -1.
struct RayBatchHit {
  float t;            ///< distance along the (unit) direction, m
  int mesh;           ///< mesh index, or -1
  float ng[3];        ///< geometric normal, W, *not* normalized (Embree's Ng)
};

struct SceneStats {
  int num_meshes = 0;
  std::int64_t num_triangles = 0;
  std::int64_t num_vertices = 0;
  double surface_area_m2 = 0.0;
  Eigen::AlignedBox3d bounds_W;     ///< of all vertices
  double build_time_s = 0.0;        ///< Commit(): BVH build, wall clock
  std::int64_t embree_bytes = 0;    ///< memory Embree holds after the build (BVH + its copies of the meshes)
  std::int64_t embree_peak_bytes = 0;  ///< its peak during the build
  std::int64_t mesh_bytes = 0;      ///< this Scene's own copy of the meshes
};

enum class BuildQuality { kLow, kMedium, kHigh };

class Scene {
 public:
  Scene();
  ~Scene();
  Scene(Scene&&) noexcept;
  Scene& operator=(Scene&&) noexcept;
  Scene(const Scene&) = delete;
  Scene& operator=(const Scene&) = delete;

  /// Adds a mesh; returns its index. Throws std::invalid_argument naming the
  /// mesh if an index is out of range, a vertex is not finite, or the
  /// reflectivity is outside [0, 1]; std::logic_error after Commit().
  int AddMesh(TriangleMesh mesh);
  /// Builds the BVH. Throws std::logic_error if called twice,
  /// std::runtime_error with Embree's message if Embree fails.
  void Commit(BuildQuality quality = BuildQuality::kMedium);
  bool is_committed() const;

  int num_meshes() const;
  const TriangleMesh& mesh(int index) const;
  std::int64_t num_triangles() const;
  /// Filled by Commit().
  const SceneStats& stats() const;

  /// Closest hit with t in [t_min, t_max] along a unit `direction` (throws
  /// std::invalid_argument if |direction| is not 1 within 1e-6, or if the scene
  /// is not committed).
  std::optional<RayHit> CastRay(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& direction_W,
                                double t_min = 0.0,
                                double t_max = std::numeric_limits<double>::infinity()) const;
  /// The same query, brute force in double precision (see the file comment).
  /// Works before Commit() too.
  std::optional<RayHit> CastRayExact(const Eigen::Vector3d& origin_W, const Eigen::Vector3d& direction_W,
                                     double t_min = 0.0,
                                     double t_max = std::numeric_limits<double>::infinity()) const;
  /// n rays; writes n hits. No checks (the scene must be committed): the hot path.
  void CastRays(int n, const RayBatch& rays, float t_min, float t_max, RayBatchHit* hits) const;

  /// The voxels (cubes of side voxel_m on a grid with a corner at
  /// grid_origin_W) that the scene's surfaces pass through, as sorted unique
  /// PackVoxel keys. Each triangle is sampled on a barycentric lattice finer
  /// than voxel_m / 4, so a voxel the surface only grazes by less than that
  /// may be missed.
  std::vector<std::int64_t> CalcSurfaceVoxels(double voxel_m, const Eigen::Vector3d& grid_origin_W) const;

  // --- For physics/scene_embree_internal.h only -----------------------------------------
  struct Impl;
  const Impl& impl() const { return *impl_; }

 private:
  std::unique_ptr<Impl> impl_;
};

/// The voxel containing p on a grid of cubes of side voxel_m with a corner at origin.
Eigen::Vector3i VoxelIndex(const Eigen::Vector3d& p_W, double voxel_m, const Eigen::Vector3d& grid_origin_W);
/// A voxel index packed in 64 bits (21 bits per axis, offset by 2^20: |i| < 2^20).
std::int64_t PackVoxel(const Eigen::Vector3i& index);
Eigen::Vector3i UnpackVoxel(std::int64_t key);

}  // namespace spinner::physics
