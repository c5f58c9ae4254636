// spinner-fov: how far the spin widens the tilted Mid-360's view (paper, Section II-B: 59 deg
// of vertical field of view become 89 deg, -22..67 deg).
//
//   [PrescribedSpin] --pose--> [Lidar: Mid-360 tilted 15 deg] --point_cloud--> collected, frame by frame
//
// 1. Sphere. The sensor at the centre of a closed sphere (every beam returns), for a static
//    level LiDAR, a static tilted one, and tilted and spinning at 5.4, 9.3 and 15.2 rad/s (the
//    paper's three anti-torque plates), examples/support/fov_runs.h: the sphere coverage (the
//    fraction of ~10,000 equal-area cells hit within 0.1, 0.5, 1, 2 s), the vertical FoV per
//    direction (the elevation extent seen at each world azimuth within one spin period), the
//    elevation envelope at 9.3 rad/s, and the duty cycle per elevation (averaged over world
//    azimuths and at the worst and best azimuth: a static sensor sees a direction always or
//    never, the spin spreads the same share over every azimuth).
// 2. Garage. Hovering 1 m above the floor of the parking garage for 10 s, tilted, spinning at
//    9.3 rad/s and not spinning: the fraction of the scene's surface, voxelized at 0.2 m, in
//    which at least one point fell.
//
// results.json: vertical_fov_deg {static, static_tilted, spinning}, elevation_envelope_deg,
// sphere_coverage {CONFIG: {"0.1", "0.5", "1", "2"}}, garage_surface_coverage; CSV, PLY.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <sstream>
#include <string>
#include <vector>

#include "examples/support/fov_runs.h"
#include "examples/support/sphere_grid.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/study/csv_table.h"
#include "spinner/study/study_options.h"

namespace spinner {
namespace {

using study::Between;
using study::Positive;
using systems::LidarParams;
using systems::PrescribedSpinParams;

constexpr double kPi = 3.14159265358979323846;

const study::StudySpec kSpec{
    "fov",
    "The field of view of the tilted Mid-360, static and spinning: sphere coverage, vertical FoV per direction, "
    "elevation envelope, duty cycle per elevation, and the surface of a parking garage seen while hovering "
    "(paper, Section II-B).",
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

std::string Key(double t) {
  std::ostringstream os;
  os << t;  // 0.1, 0.5, 1, 2, 9.3
  return os.str();
}

struct FovConfig {
  double tilt_deg = 0, sphere_s = 0, radius_m = 0, reference_rate = 0, bin_deg = 0;
  double garage_s = 0, garage_rate = 0, voxel_m = 0;
  int cells = 0, top_view_points = 0;
  std::vector<double> rates;  // the spin rates, and the reference rate among them
  Eigen::Vector3d hover_m = Eigen::Vector3d::Zero();
  LidarParams lidar;  // but the tilt and the seed

  void Serialize(study::Archive* a) {
    study::Archive l = a->Sub("lidar"), s = a->Sub("sphere"), g = a->Sub("garage");
    l.Visit("tilt_deg", &tilt_deg, study::Range{-60.0, 60.0, true, true});
    l.Visit("mount_height_m", &lidar.p_BS_m.z(), Between(-1.0, 1.0));
    l.Visit("range_noise_m", &lidar.range_noise_m, study::NonNegative(1.0));
    l.Visit("dropout_probability", &lidar.dropout_probability, Between(0.0, 0.5));
    l.Visit("threads", &lidar.num_threads, Between(1, 64));
    s.Visit("cells", &cells, Between(100, 1e6));
    s.Visit("duration_s", &sphere_s, Positive(100.0));
    s.Visit("radius_m", &radius_m, study::Range{lidar.range_min_m, lidar.range_max_m, true, true});
    s.Visit("spin_rates_rad_s", &rates, Positive(100.0), study::Lengths(1, 20));
    s.Visit("reference_spin_rate_rad_s", &reference_rate, Positive(100.0));
    if (std::find(rates.begin(), rates.end(), reference_rate) == rates.end()) rates.push_back(reference_rate);
    const double slowest = *std::min_element(rates.begin(), rates.end());
    s.Require({"duration_s", "spin_rates_rad_s", "reference_spin_rate_rad_s"}, 2 * kPi / slowest <= sphere_s + 1e-9,
              "sphere.duration_s must cover one spin period at every rate (" + Key(2 * kPi / slowest) + " s)");
    s.Visit("azimuth_bin_deg", &bin_deg, Positive(90.0));
    g.Visit("duration_s", &garage_s, Positive(1e3));
    g.Visit("hover_m", &hover_m, Between(-1e3, 1e3));
    g.Visit("spin_rate_rad_s", &garage_rate, Positive(100.0));
    g.Visit("voxel_m", &voxel_m, Between(0.05, 1.0));  // 5 cm to 1 m: a surface the coverage can resolve
    g.Visit("top_view_points", &top_view_points, Between(1, 1e7));
  }
};

LidarParams Tilted(const FovConfig& c, double tilt_deg, std::uint64_t seed) {
  LidarParams p = c.lidar;
  p.q_BS = systems::LidarTiltRotation(tilt_deg);
  p.seed = seed;
  return p;
}

struct SphereConfig {
  std::string name;
  double tilt_deg, rate;
};

void Run(const study::StudyOptions& options, const FovConfig& c, study::Results* results) {
  const auto wall0 = std::chrono::steady_clock::now();
  const bool progress = !options.quiet();
  // --- 1. The sphere. ------------------------------------------------------------------------
  physics::Scene sphere;
  sphere.AddMesh(examples::MakeInwardSphere(c.radius_m, 128, 64));
  sphere.Commit();
  const examples::EqualAreaSphereGrid grid(c.cells);
  std::vector<SphereConfig> configs = {{"static", 0.0, 0.0}, {"static_tilted", c.tilt_deg, 0.0}};
  for (double w : c.rates) configs.push_back({"spinning_" + Key(w), c.tilt_deg, w});
  std::vector<examples::SphereView> sr;
  for (const SphereConfig& s : configs) {
    PrescribedSpinParams spin;
    spin.yaw_rate_rad_s = s.rate;
    sr.push_back(examples::MeasureSphere(sphere, grid, Tilted(c, s.tilt_deg, options.seed()), spin, c.sphere_s,
                                         c.bin_deg, "fov " + s.name, progress));
  }
  const examples::SphereView& reference = sr[static_cast<size_t>(
      std::find(c.rates.begin(), c.rates.end(), c.reference_rate) - c.rates.begin()) + 2];
  results->Set("vertical_fov_deg.static", sr[0].vertical_fov_deg);
  results->Set("vertical_fov_deg.static_tilted", sr[1].vertical_fov_deg);
  results->Set("vertical_fov_deg.spinning", reference.vertical_fov_deg);
  results->Set("elevation_envelope_deg.min", reference.el_min_deg);
  results->Set("elevation_envelope_deg.max", reference.el_max_deg);
  for (size_t i = 0; i < configs.size(); ++i) {  // sphere_coverage's keys hold dots: "spinning_9.3", "0.1"
    for (double t : {0.1, 0.5, 1.0, 2.0}) {
      if (t <= c.sphere_s + 1e-9) {
        results->SetAt({"sphere_coverage", configs[i].name, Key(t)}, examples::CalcCoverageAt(sr[i].first_hit, t));
      }
    }
  }
  const LidarParams defaults;
  const double lo = defaults.elevation_min_deg, hi = defaults.elevation_max_deg, tilt = std::abs(c.tilt_deg);
  results->Set("vertical_fov_analytic_deg.static", hi - lo);
  results->Set("vertical_fov_analytic_deg.static_tilted", examples::CalcAnalyticStaticVerticalFov(c.tilt_deg, lo, hi));
  results->Set("vertical_fov_analytic_deg.spinning", std::min(90.0, hi + tilt) - std::max(-90.0, lo - tilt));
  for (size_t i = 0; i < configs.size(); ++i) {
    results->SetAt({"vertical_fov_by_config_deg", configs[i].name}, sr[i].vertical_fov_deg);
  }
  results->Set("sphere.cells", grid.num_cells());
  results->Set("sphere.azimuth_bin_deg", c.bin_deg);
  std::vector<std::string> names, duty_columns;
  study::CsvTable coverage, duty, vfov;
  std::vector<double> times, elevations, azimuths;
  for (double t = 0.0; t <= c.sphere_s + 1e-9; t += 0.01) times.push_back(t);
  for (int e = -90; e <= 90; ++e) elevations.push_back(e);
  const double bin = 360.0 / static_cast<double>(sr[0].extent_by_azimuth_deg.size());
  for (size_t b = 0; b < sr[0].extent_by_azimuth_deg.size(); ++b) {
    azimuths.push_back((static_cast<double>(b) + 0.5) * bin);
  }
  coverage.Add("t", times);
  duty.Add("elevation_deg", elevations);
  vfov.Add("azimuth_deg", azimuths);
  for (size_t i = 0; i < configs.size(); ++i) {
    const SphereConfig& s = configs[i];
    names.push_back(s.name);
    std::vector<double> at;
    for (double t : times) at.push_back(examples::CalcCoverageAt(sr[i].first_hit, t));
    coverage.Add(s.name, at);
    vfov.Add(s.name, sr[i].extent_by_azimuth_deg);
    // A static tilted sensor sees a direction always or never: its worst and best azimuths are
    // drawn; a spinning one sees every azimuth alike (its worst is its mean).
    if (s.rate > 0 || s.tilt_deg == 0.0) {
      duty.Add(duty_columns.emplace_back(s.name), sr[i].duty.mean);
    } else {
      duty.Add(duty_columns.emplace_back(s.name + "_worst_azimuth"), sr[i].duty.worst);
      duty.Add(duty_columns.emplace_back(s.name + "_best_azimuth"), sr[i].duty.best);
    }
  }
  for (size_t i = 0; i < configs.size(); ++i) {
    if (configs[i].rate > 0) duty.Add(configs[i].name + "_worst_azimuth", sr[i].duty.worst);
  }
  coverage.Write(options.out_dir() / "coverage.csv");
  duty.Write(options.out_dir() / "duty_cycle.csv");
  vfov.Write(options.out_dir() / "vertical_fov_by_azimuth.csv");

  // --- 2. The garage. ------------------------------------------------------------------------
  physics::GarageOptions go;
  go.seed = options.seed();
  const physics::Scene garage = physics::MakeGarage(go);
  const auto surface = garage.CalcSurfaceVoxels(c.voxel_m, Eigen::Vector3d::Constant(-c.voxel_m / 2));
  PrescribedSpinParams hover;
  hover.p0_m = c.hover_m;
  const auto measure = [&](double rate, const std::string& name) {
    hover.yaw_rate_rad_s = rate;
    return examples::MeasureSurfaceCoverage(garage, surface, c.voxel_m, Tilted(c, c.tilt_deg, options.seed()), hover,
                                            c.garage_s, c.top_view_points, "garage " + name, progress,
                                            options.out_dir() / ("garage_" + name + ".ply"));
  };
  const examples::SurfaceCoverage spinning = measure(c.garage_rate, "spinning"), still = measure(0.0, "static");
  results->Set("garage_surface_coverage.spinning", spinning.coverage);
  results->Set("garage_surface_coverage.static", still.coverage);
  results->Set("garage.floor_area_m2", physics::GarageFloorArea(go));
  results->Set("garage.surface_voxels", static_cast<std::int64_t>(surface.size()));
  results->Set("garage.points_spinning", static_cast<std::int64_t>(spinning.points));
  results->Set("garage.points_static", static_cast<std::int64_t>(still.points));
  examples::WriteTopView(options.out_dir() / "garage_top.csv", still, "static", spinning, "spinning");
  results->Set("wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count());

  results->AddFigure({"coverage.png", "coverage.csv", "t", names,
                      "Coverage of the sphere (" + std::to_string(grid.num_cells()) + " equal-area cells) against time",
                      "", "fraction of the sphere observed"});
  results->AddFigure({"duty_cycle.png", "duty_cycle.csv", "elevation_deg", duty_columns,
                      "Duty cycle per elevation: fraction of a spin period in the field of view", "", "duty cycle"});
  results->AddFigure({"vertical_fov_by_azimuth.png", "vertical_fov_by_azimuth.csv", "azimuth_deg", names,
                      "Vertical FoV per world azimuth within one spin period", "", "elevation extent [deg]"});
  for (const std::string which : {"static", "spinning"}) {
    results->AddFigure({"garage_top_" + which + ".png", "garage_top.csv", "x_m", {which + "_y_m"},
                        "Garage from above, 10 s hovering, " + which + " (points 0.3-2.3 m high)", "", "y [m]"});
  }
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::study::RunStudy(argc, argv, spinner::kSpec, spinner::Run); }
