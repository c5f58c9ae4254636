#pragma once
/// @file
/// The FoV study's runs (spinner-fov): a LiDAR on a prescribed motion, frame by frame,
///
///   [PrescribedSpin] --pose--> [Lidar in the scene] --point_cloud--> sink(cloud, body, lidar)
///
/// and the two measurements built on it (fov_metrics.h has the metrics):
/// - the sphere: every point's direction in the gravity-aligned frame at the body, with the
///   body's pose at the point's own time; the first time each cell of the grid was hit, the
///   vertical FoV per direction within one spin period (one frame for a static sensor) in
///   azimuth bins, the elevation envelope, and the duty cycle per elevation over one spin
///   period (90 orientations; one for a static sensor), rows every 1 deg, azimuths every 2 deg;
/// - the garage: hovering with the sensor for a while, the fraction of the scene's surface
///   voxels (physics::Scene::CalcSurfaceVoxels) in which at least one point fell, the centres
///   of those voxels as PLY, and a thinned top view of the points 0.3-2.3 m high.

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <functional>
#include <string>
#include <vector>

#include "examples/support/fov_metrics.h"
#include "examples/support/sphere_grid.h"
#include "spinner/physics/scene.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "spinner/systems/sensors/lidar.h"

namespace spinner::examples {

using LidarSink =
    std::function<void(const systems::PointCloud&, const systems::PrescribedSpin&, const systems::Lidar&)>;

/// round(duration_s / frame period) frames; each handed to `sink` once complete.
void FlyLidar(const physics::Scene& scene, const systems::LidarParams& lidar, const systems::PrescribedSpinParams& body,
              double duration_s, const std::string& label, bool progress, const LidarSink& sink);

struct SphereView {
  std::vector<double> first_hit;  ///< per cell of the grid, s (+inf: never)
  double el_min_deg = 90, el_max_deg = -90, vertical_fov_deg = 0;
  std::vector<double> extent_by_azimuth_deg;
  DutyCycle duty;  ///< rows -90..90 deg
};

/// The sensor spinning at body.yaw_rate_rad_s (0: static) for `duration_s` inside `sphere`.
SphereView MeasureSphere(const physics::Scene& sphere, const EqualAreaSphereGrid& grid,
                         const systems::LidarParams& lidar, const systems::PrescribedSpinParams& body,
                         double duration_s, double azimuth_bin_deg, const std::string& label, bool progress);

struct SurfaceCoverage {
  double coverage = 0;      ///< observed surface voxels / all surface voxels
  std::size_t points = 0;   ///< returns
  std::vector<double> top_x, top_y;  ///< at most ~top_view_points of the points 0.3-2.3 m high
};

/// The voxels are `voxel_m` cubes offset by -voxel_m / 2 (surfaces at multiples of voxel_m lie
/// mid-voxel); `surface` holds the scene's (CalcSurfaceVoxels with that grid). Writes `ply`.
SurfaceCoverage MeasureSurfaceCoverage(const physics::Scene& scene, const std::vector<std::int64_t>& surface,
                                       double voxel_m, const systems::LidarParams& lidar,
                                       const systems::PrescribedSpinParams& body, double duration_s,
                                       int top_view_points, const std::string& label, bool progress,
                                       const std::filesystem::path& ply);

/// Two coverages' top views in one CSV, each point a 4 cm dash along x (rows of NaN between
/// dashes): x_m, <name_a>_y_m, <name_b>_y_m.
void WriteTopView(const std::filesystem::path& file, const SurfaceCoverage& a, const std::string& name_a,
                  const SurfaceCoverage& b, const std::string& name_b);

}  // namespace spinner::examples
