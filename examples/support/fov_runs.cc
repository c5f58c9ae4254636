#include "examples/support/fov_runs.h"

#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <unordered_set>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/study/csv_table.h"
#include "spinner/study/progress_bar.h"

namespace spinner::examples {

void FlyLidar(const physics::Scene& scene, const systems::LidarParams& lp, const systems::PrescribedSpinParams& bp,
              double duration_s, const std::string& label, bool progress, const LidarSink& sink) {
  systems::DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<systems::PrescribedSpin>("body", bp);
  auto* lidar = builder.AddNamedSystem<systems::Lidar>("lidar", scene, lp);
  builder.Connect(body->get_pose_output_port(), lidar->get_pose_input_port());
  auto diagram = builder.Build();
  systems::Simulator sim(*diagram);
  const systems::Context& lc = diagram->GetSubsystemContext(*lidar, sim.get_context());
  const int frames = static_cast<int>(std::lround(duration_s / lidar->frame_period_s()));
  study::ProgressBar bar(label, duration_s, progress);
  for (int k = 1; k <= frames; ++k) {
    sim.AdvanceTo(k * lidar->frame_period_s());
    sim.AdvancePendingEvents();
    sink(lidar->get_point_cloud_output_port().Eval<systems::PointCloud>(lc), *body, *lidar);
    bar.Update(sim.get_context().get_time());
  }
  bar.Finish();
}

SphereView MeasureSphere(const physics::Scene& sphere, const EqualAreaSphereGrid& grid,
                         const systems::LidarParams& lp, const systems::PrescribedSpinParams& bp, double duration_s,
                         double azimuth_bin_deg, const std::string& label, bool progress) {
  constexpr double kPi = 3.14159265358979323846, kDeg = kPi / 180.0;
  std::vector<DirectionSample> dirs;
  dirs.reserve(static_cast<size_t>(duration_s * lp.points_per_second));
  SphereView r;
  FlyLidar(sphere, lp, bp, duration_s, label, progress,
           [&](const systems::PointCloud& cloud, const systems::PrescribedSpin& body, const systems::Lidar& lidar) {
             for (const systems::LidarPoint& q : cloud.points) {
               const double t = cloud.frame_start_time_s + q.time_offset_s;
               const Eigen::Vector3d d =
                   (body.CalcPose(t).linear() * lidar.X_BS().linear() * Eigen::Vector3d(q.x, q.y, q.z)).normalized();
               dirs.push_back({static_cast<float>(t), static_cast<float>(d.x()), static_cast<float>(d.y()),
                               static_cast<float>(d.z())});
               const double el = std::asin(std::clamp(d.z(), -1.0, 1.0)) / kDeg;
               r.el_min_deg = std::min(r.el_min_deg, el);
               r.el_max_deg = std::max(r.el_max_deg, el);
             }
           });
  r.first_hit = CalcFirstHitTimes(grid, dirs);
  const double rate = bp.yaw_rate_rad_s;
  const double period = rate > 0 ? 2 * kPi / rate : 1.0 / lp.frame_rate_hz;
  r.vertical_fov_deg = CalcVerticalFovPerDirection(dirs, period, azimuth_bin_deg, &r.extent_by_azimuth_deg);
  const systems::Lidar lidar(sphere, lp);
  const systems::PrescribedSpin spin(bp);
  std::vector<Eigen::Matrix3d> R_WS;
  const int samples = rate > 0 ? 90 : 1;
  for (int k = 0; k < samples; ++k) {
    R_WS.push_back(spin.CalcPose(period * k / samples).linear() * lidar.X_BS().linear());
  }
  r.duty = CalcDutyCycle(lidar, R_WS, 1.0, 2.0);
  return r;
}

SurfaceCoverage MeasureSurfaceCoverage(const physics::Scene& scene, const std::vector<std::int64_t>& surface,
                                       double voxel_m, const systems::LidarParams& lp,
                                       const systems::PrescribedSpinParams& bp, double duration_s,
                                       int top_view_points, const std::string& label, bool progress,
                                       const std::filesystem::path& ply) {
  const Eigen::Vector3d origin = Eigen::Vector3d::Constant(-voxel_m / 2);
  std::unordered_set<std::int64_t> observed;
  std::vector<Eigen::Vector2f> candidates;
  SurfaceCoverage r;
  FlyLidar(scene, lp, bp, duration_s, label, progress,
           [&](const systems::PointCloud& cloud, const systems::PrescribedSpin& body, const systems::Lidar& lidar) {
             for (const systems::LidarPoint& q : cloud.points) {
               const double t = cloud.frame_start_time_s + q.time_offset_s;
               const Eigen::Vector3d p = body.CalcPose(t) * lidar.X_BS() * Eigen::Vector3d(q.x, q.y, q.z);
               observed.insert(physics::PackVoxel(physics::VoxelIndex(p, voxel_m, origin)));
               if (p.z() > 0.3 && p.z() < 2.3) {
                 candidates.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
               }
               ++r.points;
             }
           });
  std::vector<Eigen::Vector3f> centres;
  for (const std::int64_t key : surface) {
    if (observed.count(key) == 0) continue;
    centres.push_back(
        ((physics::UnpackVoxel(key).cast<double>() + Eigen::Vector3d::Constant(0.5)) * voxel_m + origin).cast<float>());
  }
  r.coverage = static_cast<double>(centres.size()) / static_cast<double>(surface.size());
  const std::size_t stride =
      std::max<std::size_t>(1, candidates.size() / static_cast<std::size_t>(std::max(1, top_view_points)));
  for (std::size_t i = 0; i < candidates.size(); i += stride) {
    r.top_x.push_back(candidates[i].x());
    r.top_y.push_back(candidates[i].y());
  }
  std::ofstream f(ply, std::ios::binary);
  f << "ply\nformat binary_little_endian 1.0\ncomment spinner-fov: centres of the observed voxels (m, W)\n"
    << "element vertex " << centres.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const Eigen::Vector3f& p : centres) f.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
  if (!f) throw std::runtime_error("cannot write " + ply.string());
  return r;
}

void WriteTopView(const std::filesystem::path& file, const SurfaceCoverage& a, const std::string& name_a,
                  const SurfaceCoverage& b, const std::string& name_b) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  std::vector<double> x, y_a, y_b;
  for (const SurfaceCoverage* c : {&a, &b}) {
    for (std::size_t i = 0; i < c->top_x.size(); ++i) {
      const double ya = c == &a ? c->top_y[i] : nan, yb = c == &a ? nan : c->top_y[i];
      x.insert(x.end(), {c->top_x[i], c->top_x[i] + 0.04, nan});
      y_a.insert(y_a.end(), {ya, ya, nan});
      y_b.insert(y_b.end(), {yb, yb, nan});
    }
  }
  study::CsvTable top;
  top.Add("x_m", x);
  top.Add(name_a + "_y_m", y_a);
  top.Add(name_b + "_y_m", y_b);
  top.Write(file);
}

}  // namespace spinner::examples
