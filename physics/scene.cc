#include "spinner/physics/scene.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <unordered_set>

#include <embree3/rtcore.h>

#include "spinner/physics/scene_embree_internal.h"

namespace spinner::physics {

// --- TriangleMesh ---------------------------------------------------------------

void TriangleMesh::Append(const TriangleMesh& other) {
  const int offset = num_vertices();
  vertices.insert(vertices.end(), other.vertices.begin(), other.vertices.end());
  triangles.reserve(triangles.size() + other.triangles.size());
  for (const Eigen::Vector3i& t : other.triangles) triangles.push_back(t + Eigen::Vector3i::Constant(offset));
}

double TriangleMesh::CalcSurfaceArea() const {
  double area = 0.0;
  for (const Eigen::Vector3i& t : triangles) {
    const Eigen::Vector3d a = vertices[static_cast<size_t>(t[0])].cast<double>();
    const Eigen::Vector3d b = vertices[static_cast<size_t>(t[1])].cast<double>();
    const Eigen::Vector3d c = vertices[static_cast<size_t>(t[2])].cast<double>();
    area += 0.5 * (b - a).cross(c - a).norm();
  }
  return area;
}

// --- Embree plumbing ----------------------------------------------------------------

struct Scene::Impl {
  RTCDevice device = nullptr;
  RTCScene scene = nullptr;
  std::vector<TriangleMesh> meshes;
  SceneStats stats;
  bool committed = false;
  // Embree's allocations, through the device memory monitor.
  std::atomic<std::int64_t> bytes{0};
  std::atomic<std::int64_t> peak{0};
  std::string error;  // the last Embree error message

  ~Impl() {
    if (scene != nullptr) rtcReleaseScene(scene);
    if (device != nullptr) rtcReleaseDevice(device);
  }
};

namespace {

void OnEmbreeError(void* user, RTCError code, const char* message) {
  auto* impl = static_cast<Scene::Impl*>(user);
  std::ostringstream os;
  os << "Embree error " << static_cast<int>(code) << ": " << (message != nullptr ? message : "");
  impl->error = os.str();
}

bool OnEmbreeMemory(void* user, ssize_t bytes, bool /*post*/) {
  auto* impl = static_cast<Scene::Impl*>(user);
  const std::int64_t now = impl->bytes.fetch_add(static_cast<std::int64_t>(bytes)) + bytes;
  std::int64_t peak = impl->peak.load();
  while (now > peak && !impl->peak.compare_exchange_weak(peak, now)) {
  }
  return true;
}

void ThrowIfEmbreeFailed(const Scene::Impl& impl, const std::string& what) {
  const RTCError code = rtcGetDeviceError(impl.device);
  if (code != RTC_ERROR_NONE || !impl.error.empty()) {
    throw std::runtime_error(std::string("Scene: ") + what + " failed: " +
                             (impl.error.empty() ? "Embree error " + std::to_string(static_cast<int>(code))
                                                 : impl.error));
  }
}

void CheckUnit(const Eigen::Vector3d& d, const char* what) {
  if (!(std::abs(d.squaredNorm() - 1.0) < 2e-6)) {
    std::ostringstream os;
    os << "Scene::" << what << ": the direction must be a unit vector, got (" << d.transpose()
       << ") with norm " << d.norm();
    throw std::invalid_argument(os.str());
  }
}

RayHit MakeHit(const Scene::Impl& impl, const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t,
               int mesh, int triangle, Eigen::Vector3d normal) {
  RayHit hit;
  hit.distance_m = t;
  hit.point_W = origin + t * dir;
  normal.normalize();
  if (normal.dot(dir) > 0.0) normal = -normal;
  hit.normal_W = normal;
  hit.mesh = mesh;
  hit.triangle = triangle;
  hit.reflectivity = impl.meshes[static_cast<size_t>(mesh)].reflectivity;
  return hit;
}

}  // namespace

// --- Scene ------------------------------------------------------------------------

Scene::Scene() : impl_(std::make_unique<Impl>()) {}
Scene::~Scene() = default;
Scene::Scene(Scene&&) noexcept = default;
Scene& Scene::operator=(Scene&&) noexcept = default;

int Scene::AddMesh(TriangleMesh mesh) {
  if (impl_->committed) {
    throw std::logic_error("Scene::AddMesh('" + mesh.name + "'): the scene is already committed");
  }
  const std::string label = "Scene::AddMesh: mesh '" + mesh.name + "' (index " +
                            std::to_string(impl_->meshes.size()) + ")";
  if (!(mesh.reflectivity >= 0.0f && mesh.reflectivity <= 1.0f)) {
    throw std::invalid_argument(label + " has reflectivity " + std::to_string(mesh.reflectivity) +
                                ", expected a value in [0, 1]");
  }
  for (size_t i = 0; i < mesh.vertices.size(); ++i) {
    if (!mesh.vertices[i].allFinite()) {
      throw std::invalid_argument(label + ": vertex " + std::to_string(i) + " is not finite");
    }
  }
  const int nv = mesh.num_vertices();
  for (size_t i = 0; i < mesh.triangles.size(); ++i) {
    const Eigen::Vector3i& t = mesh.triangles[i];
    if (t.minCoeff() < 0 || t.maxCoeff() >= nv) {
      std::ostringstream os;
      os << label << ": triangle " << i << " has vertex indices (" << t.transpose()
         << "), expected indices in [0, " << nv << ")";
      throw std::invalid_argument(os.str());
    }
  }
  impl_->meshes.push_back(std::move(mesh));
  return static_cast<int>(impl_->meshes.size()) - 1;
}

void Scene::Commit(BuildQuality quality) {
  Impl& impl = *impl_;
  if (impl.committed) throw std::logic_error("Scene::Commit: the scene is already committed");
  const auto t0 = std::chrono::steady_clock::now();
  impl.device = rtcNewDevice("verbose=0");
  if (impl.device == nullptr) {
    throw std::runtime_error("Scene::Commit: rtcNewDevice failed: Embree error " +
                             std::to_string(static_cast<int>(rtcGetDeviceError(nullptr))));
  }
  rtcSetDeviceErrorFunction(impl.device, &OnEmbreeError, &impl);
  rtcSetDeviceMemoryMonitorFunction(impl.device, &OnEmbreeMemory, &impl);
  impl.scene = rtcNewScene(impl.device);
  const RTCBuildQuality q = quality == BuildQuality::kLow    ? RTC_BUILD_QUALITY_LOW
                            : quality == BuildQuality::kHigh ? RTC_BUILD_QUALITY_HIGH
                                                             : RTC_BUILD_QUALITY_MEDIUM;
  rtcSetSceneBuildQuality(impl.scene, q);
  SceneStats& s = impl.stats;
  s = SceneStats{};
  for (size_t m = 0; m < impl.meshes.size(); ++m) {
    const TriangleMesh& mesh = impl.meshes[m];
    s.surface_area_m2 += mesh.CalcSurfaceArea();
    s.num_triangles += mesh.num_triangles();
    s.num_vertices += mesh.num_vertices();
    s.mesh_bytes += static_cast<std::int64_t>(mesh.vertices.size() * sizeof(Eigen::Vector3f) +
                                              mesh.triangles.size() * sizeof(Eigen::Vector3i));
    for (const Eigen::Vector3f& v : mesh.vertices) s.bounds_W.extend(v.cast<double>());
    if (mesh.triangles.empty()) continue;  // nothing to hit; its ID stays unused
    RTCGeometry geometry = rtcNewGeometry(impl.device, RTC_GEOMETRY_TYPE_TRIANGLE);
    rtcSetGeometryBuildQuality(geometry, q);
    auto* vb = static_cast<float*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3,
                                                           3 * sizeof(float), mesh.vertices.size()));
    auto* ib = static_cast<unsigned*>(rtcSetNewGeometryBuffer(geometry, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3,
                                                              3 * sizeof(unsigned), mesh.triangles.size()));
    ThrowIfEmbreeFailed(impl, "allocating the buffers of mesh '" + mesh.name + "'");
    for (size_t i = 0; i < mesh.vertices.size(); ++i) {
      for (int k = 0; k < 3; ++k) vb[3 * i + static_cast<size_t>(k)] = mesh.vertices[i][k];
    }
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      for (int k = 0; k < 3; ++k) ib[3 * i + static_cast<size_t>(k)] = static_cast<unsigned>(mesh.triangles[i][k]);
    }
    rtcCommitGeometry(geometry);
    rtcAttachGeometryByID(impl.scene, geometry, static_cast<unsigned>(m));
    rtcReleaseGeometry(geometry);
    ThrowIfEmbreeFailed(impl, "attaching mesh '" + mesh.name + "'");
  }
  rtcCommitScene(impl.scene);
  ThrowIfEmbreeFailed(impl, "building the BVH (rtcCommitScene)");
  s.num_meshes = static_cast<int>(impl.meshes.size());
  s.build_time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  s.embree_bytes = impl.bytes.load();
  s.embree_peak_bytes = impl.peak.load();
  impl.committed = true;
}

bool Scene::is_committed() const { return impl_->committed; }
int Scene::num_meshes() const { return static_cast<int>(impl_->meshes.size()); }

const TriangleMesh& Scene::mesh(int index) const {
  if (index < 0 || index >= num_meshes()) {
    throw std::out_of_range("Scene::mesh(" + std::to_string(index) + "): there are " +
                            std::to_string(num_meshes()) + " meshes");
  }
  return impl_->meshes[static_cast<size_t>(index)];
}

std::int64_t Scene::num_triangles() const {
  std::int64_t n = 0;
  for (const TriangleMesh& m : impl_->meshes) n += m.num_triangles();
  return n;
}

const SceneStats& Scene::stats() const { return impl_->stats; }

std::optional<RayHit> Scene::CastRay(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                                     double t_max) const {
  if (!impl_->committed) throw std::logic_error("Scene::CastRay: the scene is not committed (call Commit())");
  CheckUnit(dir, "CastRay");
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  RTCRayHit rh;
  rh.ray.org_x = static_cast<float>(origin.x());
  rh.ray.org_y = static_cast<float>(origin.y());
  rh.ray.org_z = static_cast<float>(origin.z());
  rh.ray.dir_x = static_cast<float>(dir.x());
  rh.ray.dir_y = static_cast<float>(dir.y());
  rh.ray.dir_z = static_cast<float>(dir.z());
  rh.ray.tnear = static_cast<float>(t_min);
  rh.ray.tfar = static_cast<float>(std::min(t_max, static_cast<double>(std::numeric_limits<float>::infinity())));
  rh.ray.time = 0.0f;
  rh.ray.mask = 0xFFFFFFFFu;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.primID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
  rtcIntersect1(impl_->scene, &context, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return std::nullopt;
  return MakeHit(*impl_, origin, dir, rh.ray.tfar, static_cast<int>(rh.hit.geomID),
                 static_cast<int>(rh.hit.primID), Eigen::Vector3d(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z));
}

std::optional<RayHit> Scene::CastRayExact(const Eigen::Vector3d& origin, const Eigen::Vector3d& dir, double t_min,
                                          double t_max) const {
  CheckUnit(dir, "CastRayExact");
  double best = t_max;
  int best_mesh = -1, best_tri = -1;
  Eigen::Vector3d best_normal = Eigen::Vector3d::Zero();
  for (size_t m = 0; m < impl_->meshes.size(); ++m) {
    const TriangleMesh& mesh = impl_->meshes[m];
    for (size_t i = 0; i < mesh.triangles.size(); ++i) {
      const Eigen::Vector3i& tri = mesh.triangles[i];
      const Eigen::Vector3d a = mesh.vertices[static_cast<size_t>(tri[0])].cast<double>();
      const Eigen::Vector3d e1 = mesh.vertices[static_cast<size_t>(tri[1])].cast<double>() - a;
      const Eigen::Vector3d e2 = mesh.vertices[static_cast<size_t>(tri[2])].cast<double>() - a;
      // Moller-Trumbore.
      const Eigen::Vector3d p = dir.cross(e2);
      const double det = e1.dot(p);
      if (std::abs(det) < 1e-300) continue;
      const double inv = 1.0 / det;
      const Eigen::Vector3d s = origin - a;
      const double u = s.dot(p) * inv;
      if (u < 0.0 || u > 1.0) continue;
      const Eigen::Vector3d q = s.cross(e1);
      const double v = dir.dot(q) * inv;
      if (v < 0.0 || u + v > 1.0) continue;
      const double t = e2.dot(q) * inv;
      if (t >= t_min && t <= best) {
        best = t;
        best_mesh = static_cast<int>(m);
        best_tri = static_cast<int>(i);
        best_normal = e1.cross(e2);
      }
    }
  }
  if (best_mesh < 0) return std::nullopt;
  return MakeHit(*impl_, origin, dir, best, best_mesh, best_tri, best_normal);
}

void Scene::CastRays(int n, const RayBatch& rays, float t_min, float t_max, RayBatchHit* hits) const {
  RTCScene scene = impl_->scene;
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  for (int i = 0; i < n; ++i) {
    RTCRayHit rh;
    rh.ray.org_x = rays.ox[i];
    rh.ray.org_y = rays.oy[i];
    rh.ray.org_z = rays.oz[i];
    rh.ray.dir_x = rays.dx[i];
    rh.ray.dir_y = rays.dy[i];
    rh.ray.dir_z = rays.dz[i];
    rh.ray.tnear = t_min;
    rh.ray.tfar = t_max;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    RayBatchHit& h = hits[i];
    if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) {
      h.t = std::numeric_limits<float>::infinity();
      h.mesh = -1;
    } else {
      h.t = rh.ray.tfar;
      h.mesh = static_cast<int>(rh.hit.geomID);
      h.ng[0] = rh.hit.Ng_x;
      h.ng[1] = rh.hit.Ng_y;
      h.ng[2] = rh.hit.Ng_z;
    }
  }
}

std::vector<std::int64_t> Scene::CalcSurfaceVoxels(double voxel_m, const Eigen::Vector3d& origin) const {
  if (!(voxel_m > 0.0)) throw std::invalid_argument("Scene::CalcSurfaceVoxels: voxel_m must be positive");
  std::unordered_set<std::int64_t> keys;
  const double spacing = voxel_m / 4.0;
  for (const TriangleMesh& mesh : impl_->meshes) {
    for (const Eigen::Vector3i& tri : mesh.triangles) {
      const Eigen::Vector3d a = mesh.vertices[static_cast<size_t>(tri[0])].cast<double>();
      const Eigen::Vector3d b = mesh.vertices[static_cast<size_t>(tri[1])].cast<double>();
      const Eigen::Vector3d c = mesh.vertices[static_cast<size_t>(tri[2])].cast<double>();
      const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
      const int k = std::max(1, static_cast<int>(std::ceil(longest / spacing)));
      for (int i = 0; i <= k; ++i) {
        for (int j = 0; j <= k - i; ++j) {
          const double u = static_cast<double>(i) / k, v = static_cast<double>(j) / k;
          keys.insert(PackVoxel(VoxelIndex(a + u * (b - a) + v * (c - a), voxel_m, origin)));
        }
      }
    }
  }
  std::vector<std::int64_t> sorted(keys.begin(), keys.end());
  std::sort(sorted.begin(), sorted.end());
  return sorted;
}

Eigen::Vector3i VoxelIndex(const Eigen::Vector3d& p, double voxel_m, const Eigen::Vector3d& origin) {
  const Eigen::Vector3d q = (p - origin) / voxel_m;
  return Eigen::Vector3i(static_cast<int>(std::floor(q.x())), static_cast<int>(std::floor(q.y())),
                         static_cast<int>(std::floor(q.z())));
}

std::int64_t PackVoxel(const Eigen::Vector3i& index) {
  constexpr std::int64_t kOffset = 1 << 20, kMask = (1 << 21) - 1;
  return ((static_cast<std::int64_t>(index.x()) + kOffset) & kMask) |
         (((static_cast<std::int64_t>(index.y()) + kOffset) & kMask) << 21) |
         (((static_cast<std::int64_t>(index.z()) + kOffset) & kMask) << 42);
}

Eigen::Vector3i UnpackVoxel(std::int64_t key) {
  constexpr std::int64_t kOffset = 1 << 20, kMask = (1 << 21) - 1;
  return Eigen::Vector3i(static_cast<int>((key & kMask) - kOffset), static_cast<int>(((key >> 21) & kMask) - kOffset),
                         static_cast<int>(((key >> 42) & kMask) - kOffset));
}

RTCScene GetEmbreeScene(const Scene& scene) {
  if (!scene.is_committed()) throw std::logic_error("GetEmbreeScene: the scene is not committed");
  return scene.impl().scene;
}

}  // namespace spinner::physics
