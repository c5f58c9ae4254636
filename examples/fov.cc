// spinner-fov: how far the spin widens the tilted Mid-360's view (paper,
// Section II-B: 59 deg of vertical field of view become 89 deg, -22..67 deg).
//
//   [PrescribedSpin] --pose--> [Lidar: Mid-360 tilted 15 deg] --point_cloud--> collected, frame by frame
//
// 1. Sphere. The sensor at the centre of a closed sphere (every beam returns),
//    for a static level LiDAR, a static tilted one, and tilted and spinning at
//    5.4, 9.3 and 15.2 rad/s (the paper's three anti-torque plates). Each
//    point's direction is taken in the gravity-aligned frame at the body (axes
//    of W, origin at the sensor), with the body pose at the point's own time.
//    - sphere coverage: the fraction of ~10,000 equal-area cells of the whole
//      sphere hit within 0.1, 0.5, 1 and 2 s;
//    - vertical FoV per direction: at each world azimuth (2-degree bins), the
//      elevation extent observed within one spin period (0.1 s, one frame, for
//      a static sensor), averaged over azimuths; analytic values alongside;
//    - the elevation envelope of the tilted spinning sensor at 9.3 rad/s;
//    - the duty cycle per elevation: the fraction of a spin period for which
//      a direction at that elevation lies inside the instantaneous field of
//      view (the geometric band, not the sampled points), averaged over world
//      azimuths and at the worst and best azimuth. Averaged over azimuths a
//      tilted sensor sees as much per elevation static as spinning; the spin
//      spreads it over every azimuth (a static one sees a direction always or
//      never), which is what the worst azimuth shows.
// 2. Garage. Hovering 1 m above the floor of the parking garage for 10 s,
//    tilted, spinning at 9.3 rad/s and not spinning: the fraction of the
//    scene's surface, voxelized at 0.2 m, in which at least one point fell.
//
// results.json: vertical_fov_deg {static, static_tilted, spinning},
// elevation_envelope_deg {min, max}, sphere_coverage {CONFIG: {"0.1", "0.5",
// "1", "2"}}, garage_surface_coverage {spinning, static}; CSV for the figures
// (coverage against time, duty cycle against elevation, vertical FoV against
// azimuth, the garage from above) and PLY of the garage's observed voxels.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <memory>
#include <sstream>
#include <string>
#include <unordered_set>
#include <vector>

#include <nlohmann/json.hpp>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/study/config_values.h"
#include "spinner/study/csv_writer.h"
#include "spinner/study/progress_bar.h"
#include "spinner/study/results.h"
#include "spinner/study/study_options.h"
#include "spinner/physics/scene.h"
#include "spinner/physics/scene_generators.h"
#include "examples/support/fov_metrics.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "examples/support/sphere_grid.h"

namespace spinner {
namespace {

using study::Config;
using study::Positive;
using systems::DiagramBuilder;
using systems::Lidar;
using systems::LidarParams;
using systems::PointCloud;
using systems::PrescribedSpin;
using systems::PrescribedSpinParams;
using systems::Simulator;

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

const study::StudySpec kSpec{
    "fov",
    "The field of view of the tilted Mid-360, static and spinning: sphere coverage, vertical FoV per "
    "direction, elevation envelope, duty cycle per elevation, and the surface of a parking garage seen "
    "while hovering (paper, Section II-B).",
    R"(lidar:
  tilt_deg: 15.0                  # the paper's mount, about the body's y axis
  mount_height_m: 0.08            # sensor origin above the body origin
  range_noise_m: 0.02
  dropout_probability: 0.005
  threads: 1
sphere:
  cells: 10000                    # equal-area cells of the whole sphere
  duration_s: 2.0
  radius_m: 30.0
  spin_rates_rad_s: [5.4, 9.3, 15.2]
  reference_spin_rate_rad_s: 9.3  # the paper's 30 mm plates: vertical_fov_deg.spinning
  azimuth_bin_deg: 2.0
garage:
  duration_s: 10.0
  hover_m: [20.0, 7.5, 1.0]       # over the aisle between the south row and the middle row
  spin_rate_rad_s: 9.3
  voxel_m: 0.2
  top_view_points: 20000          # per configuration, in the figure
)"};

LidarParams MakeLidarParams(const Config& c, double tilt_deg, std::uint64_t seed) {
  LidarParams p;
  p.q_BS = systems::LidarTiltRotation(tilt_deg);
  p.p_BS_m = Eigen::Vector3d(0.0, 0.0, c.GetDouble("lidar.mount_height_m"));
  p.range_noise_m = c.GetDouble("lidar.range_noise_m");
  if (p.range_noise_m < 0.0) c.ThrowInvalid("lidar.range_noise_m", "must be >= 0");
  p.dropout_probability = c.GetDouble("lidar.dropout_probability");
  if (p.dropout_probability < 0.0 || p.dropout_probability > 0.5) {
    c.ThrowInvalid("lidar.dropout_probability", "must be in [0, 0.5]");
  }
  p.num_threads = c.GetInt("lidar.threads");
  if (p.num_threads < 1 || p.num_threads > 64) c.ThrowInvalid("lidar.threads", "must be in [1, 64]");
  p.seed = seed;
  return p;
}

/// A closed UV sphere of radius r about the origin, facing in.
physics::TriangleMesh Sphere(double r, int n_lon, int n_lat) {
  physics::TriangleMesh m{"sphere", {}, {}, 0.9f};
  for (int i = 0; i <= n_lat; ++i) {
    const double theta = kPi * i / n_lat;
    for (int j = 0; j < n_lon; ++j) {
      const double phi = 2 * kPi * j / n_lon;
      m.vertices.emplace_back(static_cast<float>(r * std::sin(theta) * std::cos(phi)),
                              static_cast<float>(r * std::sin(theta) * std::sin(phi)),
                              static_cast<float>(r * std::cos(theta)));
    }
  }
  for (int i = 0; i < n_lat; ++i) {
    for (int j = 0; j < n_lon; ++j) {
      const int a = i * n_lon + j, b = i * n_lon + (j + 1) % n_lon, c = a + n_lon, d = b + n_lon;
      m.triangles.emplace_back(a, c, d);
      m.triangles.emplace_back(a, d, b);
    }
  }
  return m;
}

/// One run: the body on its prescribed motion, the Lidar, every frame handed to `sink`.
template <class Sink>
void RunLidar(const physics::Scene& scene, const LidarParams& lp, const PrescribedSpinParams& bp, double duration,
              const std::string& label, bool progress, Sink&& sink) {
  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<PrescribedSpin>("body", bp);
  auto* lidar = builder.AddNamedSystem<Lidar>("lidar", scene, lp);
  builder.Connect(body->get_pose_output_port(), lidar->get_pose_input_port());
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  const systems::Context& lc = diagram->GetSubsystemContext(*lidar, sim.get_context());
  const int frames = static_cast<int>(std::lround(duration / lidar->frame_period_s()));
  study::ProgressBar bar(label, duration, progress);
  for (int k = 1; k <= frames; ++k) {
    sim.AdvanceTo(k * lidar->frame_period_s());
    sim.AdvancePendingEvents();
    const PointCloud& cloud = lidar->get_point_cloud_output_port().Eval<PointCloud>(lc);
    sink(cloud, *body, *lidar);
    bar.Update(sim.get_context().get_time());
  }
  bar.Finish();
}

struct SphereConfig {
  std::string name;
  double tilt_deg;
  double rate;
};

struct SphereResult {
  std::vector<double> first_hit;  // per cell, s (inf: never)
  double el_min = 90, el_max = -90;
  double vertical_fov_deg = 0;
  std::vector<double> extent_by_azimuth;
  examples::DutyCycle duty;  // rows -90..90 deg
};

SphereResult RunSphere(const physics::Scene& sphere, const Config& c, const SphereConfig& cfg,
                       const examples::EqualAreaSphereGrid& grid, std::uint64_t seed, bool progress) {
  const double duration = Positive(c, "sphere.duration_s");
  const LidarParams lp = MakeLidarParams(c, cfg.tilt_deg, seed);
  PrescribedSpinParams bp;
  bp.yaw_rate_rad_s = cfg.rate;
  std::vector<examples::DirectionSample> dirs;
  dirs.reserve(static_cast<size_t>(duration * lp.points_per_second));
  SphereResult r;
  RunLidar(sphere, lp, bp, duration, "fov " + cfg.name, progress,
           [&](const PointCloud& cloud, const PrescribedSpin& body, const Lidar& lidar) {
             const Eigen::Matrix3d R_BS = lidar.X_BS().linear();
             for (const systems::LidarPoint& q : cloud.points) {
               // The direction in the gravity-aligned frame, from the pose at the point's own time.
               const double t = cloud.frame_start_time_s + q.time_offset_s;
               const Eigen::Vector3d d =
                   (body.CalcPose(t).linear() * R_BS * Eigen::Vector3d(q.x, q.y, q.z)).normalized();
               dirs.push_back({static_cast<float>(t), static_cast<float>(d.x()), static_cast<float>(d.y()),
                               static_cast<float>(d.z())});
               const double el = std::asin(std::clamp(d.z(), -1.0, 1.0)) / kDeg;
               r.el_min = std::min(r.el_min, el);
               r.el_max = std::max(r.el_max, el);
             }
           });
  r.first_hit = examples::CalcFirstHitTimes(grid, dirs);
  const double period = cfg.rate > 0 ? 2 * kPi / cfg.rate : 1.0 / lp.frame_rate_hz;
  r.vertical_fov_deg =
      examples::CalcVerticalFovPerDirection(dirs, period, Positive(c, "sphere.azimuth_bin_deg"), &r.extent_by_azimuth);
  // The duty cycle over one spin period (one instant for a static sensor), 90 samples.
  const Lidar lidar(sphere, lp);
  const PrescribedSpin spin(bp);
  std::vector<Eigen::Matrix3d> R_WS;
  const int samples = cfg.rate > 0 ? 90 : 1;
  for (int k = 0; k < samples; ++k) {
    R_WS.push_back(spin.CalcPose(period * k / samples).linear() * lidar.X_BS().linear());
  }
  r.duty = examples::CalcDutyCycle(lidar, R_WS, 1.0, 2.0);
  return r;
}

struct GarageResult {
  double coverage = 0;
  std::size_t observed = 0, points = 0;
  std::vector<Eigen::Vector2f> top;
  std::vector<std::int64_t> voxels;
};

void WritePly(const std::filesystem::path& file, const std::vector<Eigen::Vector3f>& points) {
  std::ofstream f(file, std::ios::binary);
  f << "ply\nformat binary_little_endian 1.0\ncomment spinner-fov: centres of the observed voxels (m, W)\n"
    << "element vertex " << points.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
  for (const Eigen::Vector3f& p : points) f.write(reinterpret_cast<const char*>(p.data()), 3 * sizeof(float));
  if (!f) throw std::runtime_error("cannot write " + file.string());
}

GarageResult RunGarage(const physics::Scene& garage, const std::vector<std::int64_t>& surface, const Config& c,
                       double rate, std::uint64_t seed, const std::string& name, bool progress,
                       const std::filesystem::path& out_dir) {
  const double voxel = Positive(c, "garage.voxel_m");
  const std::vector<double> hover = c.GetDoubles("garage.hover_m");
  if (hover.size() != 3) c.ThrowInvalid("garage.hover_m", "must be [x, y, z]");
  const Eigen::Vector3d origin = Eigen::Vector3d::Constant(-voxel / 2);  // surfaces at multiples of voxel_m mid-voxel
  PrescribedSpinParams bp;
  bp.p0_m = Eigen::Vector3d(hover[0], hover[1], hover[2]);
  bp.yaw_rate_rad_s = rate;
  const LidarParams lp = MakeLidarParams(c, c.GetDouble("lidar.tilt_deg"), seed);
  std::unordered_set<std::int64_t> observed;
  std::vector<Eigen::Vector2f> candidates;
  GarageResult r;
  RunLidar(garage, lp, bp, Positive(c, "garage.duration_s"), "garage " + name, progress,
           [&](const PointCloud& cloud, const PrescribedSpin& body, const Lidar& lidar) {
             const Eigen::Isometry3d X_BS = lidar.X_BS();
             for (const systems::LidarPoint& q : cloud.points) {
               const double t = cloud.frame_start_time_s + q.time_offset_s;
               const Eigen::Vector3d p = body.CalcPose(t) * X_BS * Eigen::Vector3d(q.x, q.y, q.z);
               observed.insert(physics::PackVoxel(physics::VoxelIndex(p, voxel, origin)));
               if (p.z() > 0.3 && p.z() < 2.3) candidates.emplace_back(static_cast<float>(p.x()), static_cast<float>(p.y()));
               ++r.points;
             }
           });
  std::size_t hit = 0;
  std::vector<Eigen::Vector3f> centres;
  for (std::int64_t key : surface) {
    if (observed.count(key) == 0) continue;
    ++hit;
    centres.push_back(((physics::UnpackVoxel(key).cast<double>() + Eigen::Vector3d::Constant(0.5)) * voxel + origin)
                          .cast<float>());
  }
  r.coverage = static_cast<double>(hit) / static_cast<double>(surface.size());
  r.observed = observed.size();
  const int want = c.GetInt("garage.top_view_points");
  const std::size_t stride = std::max<std::size_t>(1, candidates.size() / static_cast<std::size_t>(std::max(1, want)));
  for (std::size_t i = 0; i < candidates.size(); i += stride) r.top.push_back(candidates[i]);
  WritePly(out_dir / ("garage_" + name + ".ply"), centres);
  return r;
}

std::string Key(double t) {
  std::ostringstream os;
  os << t;  // 0.1, 0.5, 1, 2
  return os.str();
}

int Run(const study::StudyOptions& options) {
  const Config& c = options.config();
  const auto wall0 = std::chrono::steady_clock::now();
  const bool progress = !options.quiet();
  study::Results results;
  const double tilt = c.GetDouble("lidar.tilt_deg");
  if (!(std::abs(tilt) < 60.0)) c.ThrowInvalid("lidar.tilt_deg", "must be within +/-60 deg");

  // --- 1. The sphere. ------------------------------------------------------------------
  const double duration = Positive(c, "sphere.duration_s");
  const int cells = c.GetInt("sphere.cells");
  if (cells < 100) c.ThrowInvalid("sphere.cells", "must be >= 100");
  std::vector<double> rates = c.GetDoubles("sphere.spin_rates_rad_s");
  const double reference = Positive(c, "sphere.reference_spin_rate_rad_s");
  if (std::find(rates.begin(), rates.end(), reference) == rates.end()) rates.push_back(reference);
  for (double w : rates) {
    if (!(w > 0.0)) c.ThrowInvalid("sphere.spin_rates_rad_s", "rates must be positive");
    if (2 * kPi / w > duration + 1e-9) {
      c.ThrowInvalid("sphere.duration_s", "must cover one spin period at every rate (" + Key(2 * kPi / w) + " s)");
    }
  }
  physics::Scene sphere;
  sphere.AddMesh(Sphere(Positive(c, "sphere.radius_m"), 128, 64));
  sphere.Commit();
  const examples::EqualAreaSphereGrid grid(cells);
  auto rate_name = [](double w) { return "spinning_" + Key(w); };
  std::vector<SphereConfig> configs = {{"static", 0.0, 0.0}, {"static_tilted", tilt, 0.0}};
  for (double w : rates) configs.push_back({rate_name(w), tilt, w});
  std::vector<SphereResult> sr;
  for (const SphereConfig& cfg : configs) sr.push_back(RunSphere(sphere, c, cfg, grid, options.seed(), progress));
  const SphereResult& reference_run =
      sr[static_cast<size_t>(std::find_if(configs.begin(), configs.end(),
                                          [&](const SphereConfig& s) { return s.name == rate_name(reference); }) -
                             configs.begin())];

  results.Set("vertical_fov_deg.static", sr[0].vertical_fov_deg);
  results.Set("vertical_fov_deg.static_tilted", sr[1].vertical_fov_deg);
  results.Set("vertical_fov_deg.spinning", reference_run.vertical_fov_deg);
  results.Set("elevation_envelope_deg.min", reference_run.el_min);
  results.Set("elevation_envelope_deg.max", reference_run.el_max);
  const LidarParams defaults;
  const double fov = defaults.elevation_max_deg - defaults.elevation_min_deg;
  results.Set("vertical_fov_analytic_deg.static", fov);
  results.Set("vertical_fov_analytic_deg.static_tilted",
              examples::CalcAnalyticStaticVerticalFov(tilt, defaults.elevation_min_deg, defaults.elevation_max_deg));
  results.Set("vertical_fov_analytic_deg.spinning",
              std::min(90.0, defaults.elevation_max_deg + std::abs(tilt)) -
                  std::max(-90.0, defaults.elevation_min_deg - std::abs(tilt)));
  results.Set("sphere.cells", grid.num_cells());
  results.Set("sphere.azimuth_bin_deg", Positive(c, "sphere.azimuth_bin_deg"));

  std::vector<std::string> duty_columns;
  {
    study::CsvWriter csv(options.out_dir() / "coverage.csv", [&] {
      std::vector<std::string> cols{"t"};
      for (const SphereConfig& s : configs) cols.push_back(s.name);
      return cols;
    }());
    for (double t = 0.0; t <= duration + 1e-9; t += 0.01) {
      std::vector<double> row{t};
      for (const SphereResult& r : sr) row.push_back(examples::CalcCoverageAt(r.first_hit, t));
      csv.AddRow(row);
    }
    csv.Close();
  }
  {
    // Duty cycle: a static sensor sees a direction always or never, so its worst and best
    // azimuths are drawn; a spinning one sees every azimuth alike (its worst is its mean).
    std::vector<std::string> cols{"elevation_deg"};
    auto single = [](const SphereConfig& s) { return s.rate > 0 || s.tilt_deg == 0.0; };
    for (const SphereConfig& s : configs) {
      if (single(s)) {
        cols.push_back(s.name);
      } else {
        cols.push_back(s.name + "_worst_azimuth");
        cols.push_back(s.name + "_best_azimuth");
      }
    }
    for (const SphereConfig& s : configs) {
      if (s.rate > 0) cols.push_back(s.name + "_worst_azimuth");
    }
    study::CsvWriter duty(options.out_dir() / "duty_cycle.csv", cols);
    for (int e = -90; e <= 90; ++e) {
      const size_t k = static_cast<size_t>(e + 90);
      std::vector<double> row{static_cast<double>(e)};
      for (size_t i = 0; i < configs.size(); ++i) {
        if (single(configs[i])) {
          row.push_back(sr[i].duty.mean[k]);
        } else {
          row.push_back(sr[i].duty.worst[k]);
          row.push_back(sr[i].duty.best[k]);
        }
      }
      for (size_t i = 0; i < configs.size(); ++i) {
        if (configs[i].rate > 0) row.push_back(sr[i].duty.worst[k]);
      }
      duty.AddRow(row);
    }
    duty.Close();
    duty_columns.assign(cols.begin() + 1, cols.end());
    duty_columns.resize(duty_columns.size() - rates.size());  // the figure leaves out the spinning worst (= mean)
    cols.assign(1, "azimuth_deg");
    for (const SphereConfig& s : configs) cols.push_back(s.name);
    study::CsvWriter vfov(options.out_dir() / "vertical_fov_by_azimuth.csv", cols);
    const double bin = 360.0 / static_cast<double>(sr[0].extent_by_azimuth.size());
    for (size_t b = 0; b < sr[0].extent_by_azimuth.size(); ++b) {
      std::vector<double> row{(static_cast<double>(b) + 0.5) * bin};
      for (const SphereResult& r : sr) row.push_back(r.extent_by_azimuth[b]);
      vfov.AddRow(row);
    }
    vfov.Close();
  }

  // --- 2. The garage. ------------------------------------------------------------------
  physics::GarageOptions go;
  go.seed = options.seed();
  const physics::Scene garage = physics::MakeGarage(go);
  const double voxel = Positive(c, "garage.voxel_m");
  const std::vector<std::int64_t> surface = garage.CalcSurfaceVoxels(voxel, Eigen::Vector3d::Constant(-voxel / 2));
  const double garage_rate = Positive(c, "garage.spin_rate_rad_s");
  const GarageResult spinning =
      RunGarage(garage, surface, c, garage_rate, options.seed(), "spinning", progress, options.out_dir());
  const GarageResult still = RunGarage(garage, surface, c, 0.0, options.seed(), "static", progress, options.out_dir());
  results.Set("garage_surface_coverage.spinning", spinning.coverage);
  results.Set("garage_surface_coverage.static", still.coverage);
  results.Set("garage.floor_area_m2", physics::GarageFloorArea(go));
  results.Set("garage.surface_voxels", static_cast<std::int64_t>(surface.size()));
  results.Set("garage.points_spinning", static_cast<std::int64_t>(spinning.points));
  results.Set("garage.points_static", static_cast<std::int64_t>(still.points));
  {
    // Top view: each point a 4 cm dash (rows of nan separate them), one column per configuration.
    study::CsvWriter top(options.out_dir() / "garage_top.csv", {"x_m", "static_y_m", "spinning_y_m"});
    const double nan = std::numeric_limits<double>::quiet_NaN();
    for (const auto& [points, column] : {std::make_pair(&still.top, 0), std::make_pair(&spinning.top, 1)}) {
      for (const Eigen::Vector2f& p : *points) {
        const double y0 = column == 0 ? p.y() : nan, y1 = column == 1 ? p.y() : nan;
        top.AddRow({p.x(), y0, y1});
        top.AddRow({p.x() + 0.04, y0, y1});
        top.AddRow({nan, nan, nan});
      }
    }
    top.Close();
  }
  results.Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());

  std::vector<std::string> names;
  for (const SphereConfig& s : configs) names.push_back(s.name);
  study::FigureSpec cov;
  cov.file = "coverage.png";
  cov.csv = "coverage.csv";
  cov.y = names;
  cov.title = "Coverage of the sphere (" + std::to_string(grid.num_cells()) + " equal-area cells) against time";
  cov.ylabel = "fraction of the sphere observed";
  results.AddFigure(cov);
  study::FigureSpec duty;
  duty.file = "duty_cycle.png";
  duty.csv = "duty_cycle.csv";
  duty.x = "elevation_deg";
  duty.y = duty_columns;
  duty.title = "Duty cycle per elevation: fraction of a spin period in the field of view";
  duty.ylabel = "duty cycle";
  results.AddFigure(duty);
  study::FigureSpec vf;
  vf.file = "vertical_fov_by_azimuth.png";
  vf.csv = "vertical_fov_by_azimuth.csv";
  vf.x = "azimuth_deg";
  vf.y = names;
  vf.title = "Vertical FoV per world azimuth within one spin period";
  vf.ylabel = "elevation extent [deg]";
  results.AddFigure(vf);
  for (const char* which : {"static", "spinning"}) {
    study::FigureSpec g;
    g.file = std::string("garage_top_") + which + ".png";
    g.csv = "garage_top.csv";
    g.x = "x_m";
    g.y = {std::string(which) + "_y_m"};
    g.title = std::string("Garage from above, 10 s hovering, ") + which + " (points 0.3-2.3 m high)";
    g.ylabel = "y [m]";
    results.AddFigure(g);
  }

  // sphere_coverage's keys ("0.1", "spinning_9.3") hold dots, which Results reads as paths:
  // the document is completed here and written like Results::Write (a temporary, renamed).
  nlohmann::ordered_json doc = nlohmann::ordered_json::parse(results.Dump(options.name(), options.seed()));
  nlohmann::ordered_json coverage = nlohmann::ordered_json::object();
  nlohmann::ordered_json by_config = nlohmann::ordered_json::object();
  for (size_t i = 0; i < configs.size(); ++i) {
    nlohmann::ordered_json at = nlohmann::ordered_json::object();
    for (double t : {0.1, 0.5, 1.0, 2.0}) {
      if (t <= duration + 1e-9) at[Key(t)] = examples::CalcCoverageAt(sr[i].first_hit, t);
    }
    coverage[configs[i].name] = at;
    by_config[configs[i].name] = sr[i].vertical_fov_deg;
  }
  nlohmann::ordered_json ordered = nlohmann::ordered_json::object();
  for (auto it = doc.begin(); it != doc.end(); ++it) {
    ordered[it.key()] = it.value();
    if (it.key() == "elevation_envelope_deg") ordered["sphere_coverage"] = coverage;
    if (it.key() == "vertical_fov_analytic_deg") ordered["vertical_fov_by_config_deg"] = by_config;
  }
  const std::filesystem::path file = options.out_dir() / "results.json";
  const std::filesystem::path tmp = options.out_dir() / "results.json.tmp";
  {
    std::ofstream f(tmp);
    f << ordered.dump(2) << "\n";
    if (!f) throw std::runtime_error("cannot write " + tmp.string());
  }
  std::filesystem::rename(tmp, file);
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
