// Bad input to the studies, as a user gives it: each is refused before the run with exit
// status 2 and one line on stderr that names the key the user wrote and where it came from,
// and leaves no results.json behind.
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>

#include "tests/test_utilities/run_study.h"

namespace {

using ::spinner::testing::ReadFile;

struct Refusal {
  int status = -1;
  std::string message;  // stderr
  bool results_left = false;
};

// Runs spinner-<study> with `args` into a fresh directory that holds an earlier run's results.
// The directory and the log are the test's own (ctest runs the tests of this file at once).
Refusal RunBad(const std::string& study, const std::string& args, bool own_out = true) {
  const std::string test = ::testing::UnitTest::GetInstance()->current_test_info()->name();
  const auto out = std::filesystem::temp_directory_path() / ("spinner-config-errors-" + test + "-" + study);
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  std::ofstream(out / "results.json") << "{\"study\": \"" << study << "\"}\n";
  const auto log = out.parent_path() / ("spinner-config-errors-" + test + "-" + study + ".log");
  Refusal r;
  r.status = ::spinner::testing::RunStudyBinary(
      "spinner-" + study, (own_out ? "--out " + out.string() + " " : std::string()) + args, log);
  r.message = ReadFile(log);
  r.results_left = std::filesystem::exists(out / "results.json");
  return r;
}

// Exit 2, one line, naming `key` and `origin`; no results.json claims success.
void ExpectRefused(const std::string& study, const std::string& args, const std::string& key,
                   const std::string& origin) {
  const Refusal r = RunBad(study, args);
  EXPECT_EQ(r.status, 2) << study << " " << args << ": " << r.message;
  EXPECT_EQ(r.message.find('\n'), r.message.size() - 1) << "one line: " << r.message;
  EXPECT_NE(r.message.find("'" + key + "'"), std::string::npos) << r.message;
  EXPECT_NE(r.message.find(origin), std::string::npos) << r.message;
  EXPECT_EQ(r.message.find("defaults"), std::string::npos) << r.message;
  EXPECT_FALSE(r.results_left && r.status != 0) << study << " " << args;
}

TEST(ConfigErrorsTest, TheOscillatorRefusesRunsWithoutAPhysicalRange) {
  // A step of 1e308 s would run one step and report its error as a result; 1e9 s would log
  // a billion samples.
  ExpectRefused("oscillator", "--set open_loop.step_s=1e308", "open_loop.step_s",
                "--set open_loop.step_s=1e308");
  ExpectRefused("oscillator", "--set open_loop.t_end_s=1e9", "open_loop.t_end_s",
                "--set open_loop.t_end_s=1e9");
  ExpectRefused("oscillator", "--set open_loop.t_end_s=0.005", "open_loop.t_end_s",
                "--set open_loop.t_end_s=0.005");
}

TEST(ConfigErrorsTest, TrackChecksEveryKeyBeforeItFlies) {
  // An unknown integrator is a configuration error, as in every study.
  ExpectRefused("track", "--set study.integrator=rk5", "study.integrator", "--set study.integrator=rk5");
  // A key the chosen options do not use (the LIO's scene, flying on the state feed) is checked too.
  ExpectRefused("track", "--set lio_scene.origin_m=[1,2]", "lio_scene.origin_m", "--set lio_scene.origin_m=[1,2]");
  // The key itself is range-checked, not a consistency check that trips over its effect.
  ExpectRefused("track", "--set spinner.airframe.mass_kg=1e308", "spinner.airframe.mass_kg",
                "--set spinner.airframe.mass_kg=1e308");
  ExpectRefused("track", "--set lio.map_leaf_m=0.3", "lio.map_leaf_m", "--set lio.map_leaf_m=0.3");
  ExpectRefused("track", "--set lio.map_leaf_m=-1", "lio.map_leaf_m", "--set lio.map_leaf_m=-1");
  ExpectRefused("track", "--set study.laps=0", "study.laps", "--set study.laps=0");
}

TEST(ConfigErrorsTest, EveryStudyRangeChecksItsKeys) {
  // A voxel of 1e308 m would cover the whole garage in one voxel and report a coverage of 1.
  ExpectRefused("fov", "--set garage.voxel_m=1e308", "garage.voxel_m", "--set garage.voxel_m=1e308");
  ExpectRefused("fov", "--set sphere.radius_m=100", "sphere.radius_m", "--set sphere.radius_m=100");
  ExpectRefused("gust", "--set study.integrator=rk5", "study.integrator", "--set study.integrator=rk5");
  ExpectRefused("gust", "--set study.duration_s=4", "study.duration_s", "--set study.duration_s=4");
  ExpectRefused("plates", "--set study.widths_mm=[20,30,300]", "study.widths_mm", "--set study.widths_mm=[20,30,300]");
  ExpectRefused("plates", "--set controller.attitude_damping=0", "controller.attitude_damping",
                "--set controller.attitude_damping=0");
  ExpectRefused("navigate", "--set mission.garage_waypoints_m=[1,2,3,4]", "mission.garage_waypoints_m",
                "--set mission.garage_waypoints_m=[1,2,3,4]");
  ExpectRefused("navigate", "--set forest_wind.sigma_m_s=[1,2]", "forest_wind.sigma_m_s",
                "--set forest_wind.sigma_m_s=[1,2]");
}

TEST(ConfigErrorsTest, TheSimulatedSensorsErrorsAreRangeChecked) {
  ExpectRefused("navigate", "--set sensors.lidar_imu.time_offset_s=0.05", "sensors.lidar_imu.time_offset_s",
                "--set sensors.lidar_imu.time_offset_s=0.05");
  ExpectRefused("navigate", "--set sensors.imu.vibration.harmonics=[0]", "sensors.imu.vibration.harmonics",
                "--set sensors.imu.vibration.harmonics=[0]");
  ExpectRefused("track", "--set sensors.lidar.extrinsic_error_m=[0.01,0]", "sensors.lidar.extrinsic_error_m",
                "--set sensors.lidar.extrinsic_error_m=[0.01,0]");
  ExpectRefused("track", "--set sensors.lidar.self_return_blade_fraction=2", "sensors.lidar.self_return_blade_fraction",
                "--set sensors.lidar.self_return_blade_fraction=2");
  // A de-spun LiDAR needs the LIO (track flies on the state sensor by default), and excludes self returns.
  ExpectRefused("track", "--set sensors.lidar.despun=true", "sensors.lidar.despun", "--set sensors.lidar.despun=true");
  ExpectRefused("navigate", "--set sensors.lidar.self_returns=true --set sensors.lidar.despun=true",
                "sensors.lidar.despun", "--set sensors.lidar.despun=true");
}

TEST(ConfigErrorsTest, TheReplaysKeysAreRangeChecked) {
  ExpectRefused("track", "--set replay.pose_rate_hz=0", "replay.pose_rate_hz", "--set replay.pose_rate_hz=0");
  ExpectRefused("gust", "--set replay.horizon_rate_hz=-1", "replay.horizon_rate_hz", "--set replay.horizon_rate_hz=-1");
  ExpectRefused("navigate", "--set replay.frame_points=1", "replay.frame_points", "--set replay.frame_points=1");
  ExpectRefused("navigate", "--set replay.map_period_s=1e9", "replay.map_period_s", "--set replay.map_period_s=1e9");
  ExpectRefused("track", "--set replay.plan_samples=1.5", "replay.plan_samples", "--set replay.plan_samples=1.5");
  ExpectRefused("gust", "--set replay.enabled=maybe", "replay.enabled", "--set replay.enabled=maybe");
}

TEST(ConfigErrorsTest, TheHardwareApplicationChecksItsAddressesBeforeItBinds) {
  ExpectRefused("fly", "--set fcu.address=localhost", "fcu.address", "--set fcu.address=localhost");
  ExpectRefused("fly", "--set livox.bind_address=300.1.1.1", "livox.bind_address", "--set livox.bind_address=300.1.1.1");
  ExpectRefused("fly", "--set fcu.port=70000", "fcu.port", "--set fcu.port=70000");
  ExpectRefused("fly", "--set fcu.signing_key_hex=0123", "fcu.signing_key_hex", "--set fcu.signing_key_hex=0123");
  ExpectRefused("fly", "--set sensors.lidar.despun=true", "sensors.lidar.despun", "--set sensors.lidar.despun=true");
  ExpectRefused("fcu-emulator", "--set mavlink.bind_address=my-host", "mavlink.bind_address",
                "--set mavlink.bind_address=my-host");
  ExpectRefused("integrators", "--set reference.integrator=rk4", "reference.integrator",
                "--set reference.integrator=rk4");
}

TEST(ConfigErrorsTest, HelpExamplesNameRealKeys) {
  const auto log = std::filesystem::temp_directory_path() / "spinner-config-errors-help.log";
  ASSERT_EQ(::spinner::testing::RunStudyBinary("spinner-track", "--help", log), 0);
  const std::string help = ReadFile(log);
  EXPECT_EQ(help.find("plant.mass"), std::string::npos) << help;
  EXPECT_NE(help.find("e.g. --set spinner.airframe.mass_kg=1.15"), std::string::npos) << help;
  EXPECT_NE(help.find("  spinner.airframe.mass_kg: a number in (0, 100]\n"), std::string::npos) << help;
}

TEST(ConfigErrorsTest, TheCommandLineAndTheFilesAreCheckedBeforeTheRun) {
  const auto dir = std::filesystem::temp_directory_path() / "spinner-config-errors-files";
  std::filesystem::create_directories(dir);
  Refusal r = RunBad("oscillator", "--config " + dir.string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.message.find("it is a directory"), std::string::npos) << r.message;
  std::ofstream(dir / "empty.yaml").close();
  r = RunBad("oscillator", "--config " + (dir / "empty.yaml").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.message.find("holds no keys"), std::string::npos) << r.message;
  std::ofstream(dir / "twice.yaml") << "plant:\n  mass_kg: 2.0\n  mass_kg: 3.0\n";
  r = RunBad("oscillator", "--config " + (dir / "twice.yaml").string());
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.message.find("twice.yaml:3: config key 'plant.mass_kg' is given twice"), std::string::npos)
      << r.message;
  EXPECT_FALSE(r.results_left);
  r = RunBad("oscillator", "--out /proc/self", false);
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.message.find("--out /proc/self: cannot write into the output directory"), std::string::npos)
      << r.message;
}

}  // namespace
