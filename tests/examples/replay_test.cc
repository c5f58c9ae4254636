// A flight's replay/ as the viewer reads it, against the flight's truth: spinner-navigate's
// short forest mission (the onboard planner on the LIO: every layer), read back with the
// decoders. Pose times on the configured grid, true positions equal to trajectories.csv's,
// counts equal to the manifest's, frames whose de-skewed points lie on the scene's surfaces
// where the raw ones (the smear of the spinning sensor) do not, the LIO map's records adding
// up to its size; and replay.enabled: false writing none.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "examples/support/mission_scene.h"
#include "spinner/study/archive.h"
#include "spinner/study/config.h"
#include "spinner/viewer/replay_records.h"
#include "tests/test_utilities/run_study.h"

namespace spinner::viewer {
namespace {

using ::spinner::testing::ReadFile;
namespace fs = std::filesystem;

// trajectories.csv as columns by name.
std::map<std::string, std::vector<double>> ReadCsv(const fs::path& file) {
  std::ifstream in(file);
  std::string line;
  std::getline(in, line);
  std::vector<std::string> names;
  std::stringstream header(line);
  for (std::string name; std::getline(header, name, ',');) names.push_back(name);
  std::map<std::string, std::vector<double>> columns;
  while (std::getline(in, line)) {
    std::stringstream row(line);
    std::string cell;
    for (std::size_t i = 0; i < names.size() && std::getline(row, cell, ','); ++i) {
      columns[names[i]].push_back(std::stod(cell));
    }
  }
  return columns;
}

double Median(std::vector<double> v) {
  if (v.empty()) return NAN;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(v.size() / 2), v.end());
  return v[v.size() / 2];
}

// |range to the scene's surface along the ray from `origin` through p - |p - origin||: how far
// p lies from the surface the sensor saw (NaN if the ray hits nothing).
double SurfaceError(const physics::Scene& scene, const Eigen::Vector3f& origin, const Eigen::Vector3f& p) {
  const Eigen::Vector3d o = origin.cast<double>(), d = (p - origin).cast<double>();
  if (d.norm() < 0.5) return NAN;
  const auto hit = scene.CastRay(o, d.normalized(), 0.0, 100.0);
  return hit ? std::abs(hit->distance_m - d.norm()) : NAN;
}

// The run's output folder: one mission for all the checks, in a folder of this process's own (ctest
// may run this binary's tests at once).
fs::path* out_ = nullptr;

nlohmann::json Manifest() {
  std::ifstream in(*out_ / "replay" / "manifest.json");
  return nlohmann::json::parse(in);
}
std::vector<Bytes> Records(const std::string& layer) {
  return ReadRecordFile((*out_ / "replay" / (layer + ".bin")).string());
}

void CheckManifestCountsEveryLayerTheFlightHas() {
  const nlohmann::json m = Manifest();
  EXPECT_EQ(m.at("format"), "spinner-replay");
  EXPECT_EQ(m.at("version"), 1);
  EXPECT_EQ(m.at("study"), "navigate");
  EXPECT_NEAR(m.at("t1").get<double>(), 6.0, 1e-9);
  EXPECT_EQ(m.at("vehicle").at("rotors"), 3);
  EXPECT_NEAR(m.at("vehicle").at("arm_length_m").get<double>(), 0.125, 1e-3);  // spinner.yaml's hubs
  for (const char* layer : {"poses", "horizon", "frames", "lio_map", "occupancy", "plans"}) {
    SCOPED_TRACE(layer);
    ASSERT_TRUE(m.at("layers").contains(layer));
    const auto& l = m.at("layers").at(layer);
    EXPECT_EQ(l.at("file"), std::string(layer) + ".bin");
    EXPECT_EQ(l.at("records").get<std::size_t>(), Records(layer).size());
    EXPECT_GT(l.at("records").get<std::size_t>(), 0u);
    EXPECT_EQ(l.at("bytes").get<std::uintmax_t>(), fs::file_size(*out_ / "replay" / (std::string(layer) + ".bin")));
  }
  EXPECT_EQ(m.at("layers").at("frames").at("point_budget"), 2000);
}

void CheckPosesAreOnTheConfiguredGridAndTheirTruthIsTheCsvs() {
  const std::vector<Bytes> records = Records("poses");
  ASSERT_EQ(records.size(), 301u);  // 0 to 6 s at 50 Hz
  std::vector<PoseRecord> poses;
  for (std::size_t k = 0; k < records.size(); ++k) {
    poses.push_back(DecodePose(records[k].data(), records[k].size()));
    ASSERT_NEAR(poses.back().t, 0.02 * static_cast<double>(k), 1e-9);
  }
  const auto csv = ReadCsv(*out_ / "trajectories.csv");
  ASSERT_GT(csv.at("t").size(), 100u);
  std::size_t matched = 0;
  for (std::size_t i = 0; i < csv.at("t").size(); ++i) {
    const double t = csv.at("t")[i];
    const auto k = static_cast<std::size_t>(std::lround(t / 0.02));
    if (k >= poses.size() || std::abs(poses[k].t - t) > 1e-9) continue;
    ++matched;
    const Eigen::Vector3d truth(csv.at("true_x_m")[i], csv.at("true_y_m")[i], csv.at("true_z_m")[i]);
    const Eigen::Vector3d est(csv.at("est_x_m")[i], csv.at("est_y_m")[i], csv.at("est_z_m")[i]);
    const Eigen::Vector3d ref(csv.at("ref_x_m")[i], csv.at("ref_y_m")[i], csv.at("ref_z_m")[i]);
    ASSERT_LT((poses[k].true_p.cast<double>() - truth).norm(), 1e-5) << "t " << t;  // f32 of ~30 m
    ASSERT_LT((poses[k].est_p.cast<double>() - est).norm(), 1e-5) << "t " << t;
    ASSERT_LT((poses[k].ref_p.cast<double>() - ref).norm(), 1e-5) << "t " << t;
    ASSERT_NEAR(poses[k].omega_B.z(), csv.at("yaw_rate_rad_s")[i], 1e-4);
    ASSERT_NEAR(poses[k].true_q.norm(), 1.0f, 1e-5f);
  }
  EXPECT_EQ(matched, csv.at("t").size());  // the CSV's samples (every 20 ms) are on the grid
  // Hover rotor speeds: ~ 1000 rad/s.
  EXPECT_GT(poses.back().rotor_rad_s.minCoeff(), 300.0f);
  EXPECT_LT(poses.back().rotor_rad_s.maxCoeff(), 3000.0f);
}

void CheckDeskewedPointsLieOnTheScenesSurfacesRawOnesAreSmeared() {
  // The mission's forest, from the run's own configuration.
  const study::Config config = study::Config::FromDefaults(ReadFile(*out_ / "effective_config.yaml"));
  study::Archive archive(config);
  examples::SceneConfig scene_config;
  scene_config.Serialize(&archive);
  std::ifstream in(*out_ / "results.json");
  const auto start = nlohmann::json::parse(in).at("start_m").get<std::vector<double>>();
  const examples::BuiltScene built = examples::BuildScene(scene_config, Eigen::Vector2d(start[0], start[1]));

  const std::vector<Bytes> records = Records("frames");
  ASSERT_GT(records.size(), 40u);  // 10 Hz over 6 s
  std::vector<double> raw_error, deskewed_error;
  double raw_shift = 0.0;
  std::size_t shifted = 0;
  std::int64_t last_index = -1;
  for (std::size_t f = 0; f < records.size(); ++f) {
    const FrameRecord r = DecodeFrame(records[f].data(), records[f].size());
    ASSERT_GT(r.t, r.t_start);
    ASSERT_LE(r.t - r.t_start, 0.12);  // a 10 Hz frame
    ASSERT_GT(static_cast<std::int64_t>(r.frame_index), last_index);
    last_index = r.frame_index;
    ASSERT_EQ(r.raw.size(), 2000u);
    for (std::size_t i = 0; i < r.raw.size(); ++i) {
      ASSERT_GE(r.point_t[i], r.t_start - 1e-9);
      ASSERT_LE(r.point_t[i], r.t + 1e-9);
      raw_shift += (r.raw[i] - r.deskewed[i]).norm();
      ++shifted;
    }
    if (f % 5 != 0) continue;
    for (std::size_t i = 0; i < r.raw.size(); i += 10) {
      const double e_raw = SurfaceError(built.scene, r.origin, r.raw[i]);
      const double e_deskewed = SurfaceError(built.scene, r.origin, r.deskewed[i]);
      if (std::isfinite(e_raw) && std::isfinite(e_deskewed)) {
        raw_error.push_back(e_raw);
        deskewed_error.push_back(e_deskewed);
      }
    }
  }
  // A spinning sensor: de-skew moves the points by metres on average.
  EXPECT_GT(raw_shift / static_cast<double>(shifted), 0.5);
  ASSERT_GT(deskewed_error.size(), 1000u);
  const double raw_median = Median(raw_error), deskewed_median = Median(deskewed_error);
  std::printf("replay frames: median distance to the surface along the ray, raw %.3f m, de-skewed %.3f m; "
              "mean raw-to-deskewed shift %.2f m\n", raw_median, deskewed_median,
              raw_shift / static_cast<double>(shifted));
  EXPECT_LT(deskewed_median, 0.05) << "raw " << raw_median;
  EXPECT_GT(raw_median, 5.0 * deskewed_median) << "deskewed " << deskewed_median;
}

void CheckTheMapHorizonOccupancyAndPlansAreWhatTheFlightHad() {
  // The LIO map: the records add up to its size (no point leaves a 60 m map in 6 s).
  std::uint64_t added = 0, total = 0;
  double t_prev = -1.0;
  for (const Bytes& b : Records("lio_map")) {
    const MapRecord r = DecodeMap(b.data(), b.size());
    EXPECT_NEAR(r.t, std::round(r.t), 0.002);  // at the first step after each second
    EXPECT_GT(r.t, t_prev + 0.5);
    t_prev = r.t;
    added += r.added.size();
    total = r.total;
  }
  EXPECT_EQ(added, total);
  EXPECT_GT(total, 1000u);
  std::ifstream in(*out_ / "results.json");
  EXPECT_GE(nlohmann::json::parse(in).at("map_points").get<double>(), static_cast<double>(total));

  const std::vector<Bytes> horizon = Records("horizon");
  EXPECT_GE(horizon.size(), 100u);  // 20 Hz for 6 s
  for (const Bytes& b : horizon) {
    const HorizonRecord h = DecodeHorizon(b.data(), b.size());
    ASSERT_EQ(h.p.size(), 21u);  // N = 20
    EXPECT_EQ(h.status, 0u);
    EXPECT_LT((h.p.front() - h.ref.front()).norm(), 0.5f);
    EXPECT_GT(h.solve_ms, 0.0f);
  }

  std::size_t occupied = 0;
  for (const Bytes& b : Records("occupancy")) {
    const OccupancyRecord o = DecodeOccupancy(b.data(), b.size());
    EXPECT_FLOAT_EQ(o.voxel_m, 0.2f);
    occupied += o.added.size();
    occupied -= std::min(occupied, o.removed.size());
  }
  EXPECT_GT(occupied, 100u);

  for (const Bytes& b : Records("plans")) {
    const PlanRecord p = DecodePlan(b.data(), b.size());
    ASSERT_EQ(p.p.size(), 40u);
    EXPECT_LE(p.t_begin, p.t_end);
  }
}

TEST(ReplayTest, AShortForestMissionsReplayIsItsTruth) {
  fs::path out = fs::temp_directory_path() / ("spinner-replay-navigate-" + std::to_string(::getpid()));
  out_ = &out;
  fs::remove_all(out);
  fs::create_directories(out);
  ASSERT_EQ(::spinner::testing::RunStudyBinary(
                "spinner-navigate",
                "--set scene.name=forest --set scene.seed=3 --set mission.forest_goals_xy_m=[20,30] "
                "--set mission.max_time_s=6 --set replay.pose_rate_hz=50 --out " + out.string(),
                out / "log.txt"),
            0)
      << ReadFile(out / "log.txt");
  {
    SCOPED_TRACE("the manifest counts every layer the flight has");
    CheckManifestCountsEveryLayerTheFlightHas();
  }
  {
    SCOPED_TRACE("poses are on the configured grid and their truth is the CSV's");
    CheckPosesAreOnTheConfiguredGridAndTheirTruthIsTheCsvs();
  }
  {
    SCOPED_TRACE("de-skewed points lie on the scene's surfaces, raw ones are smeared");
    CheckDeskewedPointsLieOnTheScenesSurfacesRawOnesAreSmeared();
  }
  {
    SCOPED_TRACE("the map, horizon, occupancy and plans are what the flight had");
    CheckTheMapHorizonOccupancyAndPlansAreWhatTheFlightHad();
  }
  if (!::testing::Test::HasFailure()) fs::remove_all(out);  // kept to look at otherwise
  out_ = nullptr;
}

TEST(ReplayOffTest, ReplayEnabledFalseWritesNoReplay) {
  const fs::path out = fs::temp_directory_path() / ("spinner-replay-off-" + std::to_string(::getpid()));
  fs::remove_all(out);
  fs::create_directories(out);
  ASSERT_EQ(::spinner::testing::RunStudyBinary(
                "spinner-navigate",
                "--set mission.planner=oracle --set mission.max_time_s=0.5 --set replay.enabled=false --out " +
                    out.string(),
                out / "log.txt"),
            0)
      << ReadFile(out / "log.txt");
  EXPECT_TRUE(fs::exists(out / "results.json"));
  EXPECT_FALSE(fs::exists(out / "replay"));
}

}  // namespace
}  // namespace spinner::viewer
