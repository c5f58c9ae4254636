// Runs spinner-navigate as a user would. A short mission on a seeded forest: the vehicle plans
// on its own map (the onboard planner) from the clearing to a goal 15 m east, and must reach it
// without a collision on the LIO. And the CI guard on the estimator in the loop: the oracle's
// garage route (the first 15 s: 2 s of hover, then ~10 m along the south aisle at up to
// 0.8 m/s), flown on the LIO with nothing from the truth but the start pose.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_utilities/run_study.h"

namespace {

int RunStudy(const std::string& args, const std::filesystem::path& log) {
  return ::spinner::testing::RunStudyBinary("spinner-navigate", args, log);
}
using ::spinner::testing::ReadFile;

TEST(NavigateExampleTest, AShortForestMissionOnItsOwnMapReachesItsGoalWithoutCollision) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-navigate-forest";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  ASSERT_EQ(RunStudy("--set scene.name=forest --set scene.seed=3 --set mission.forest_goals_xy_m=[20,30] "
                     "--set mission.timeout_s=40 --out " + out.string(), out / "log.txt"),
            0)
      << ReadFile(out / "log.txt");
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  EXPECT_EQ(r.at("mission_planner").get<std::string>(), "onboard");
  EXPECT_EQ(r.at("estimator").get<std::string>(), "lio");
  EXPECT_TRUE(r.at("reached").get<bool>()) << ReadFile(out / "log.txt");
  EXPECT_FALSE(r.at("collision").get<bool>());
  EXPECT_TRUE(r.at("success").get<bool>());
  // Bounds at about twice (half, for what must stay high) the measured figures. This run
  // (seed 1, forest seed 3) measured: reached in 12.5 s (2 s of hover included) over 14.5 m,
  // min clearance 0.55 m, ATE 0.0064 m, 34 plans, 9 attempts that found none, no braking stop.
  EXPECT_GT(r.at("min_clearance_m").get<double>(), 0.27);
  EXPECT_LT(r.at("ate_rmse_m").get<double>(), 0.013);
  EXPECT_GT(r.at("planner").at("replans").get<double>(), 17.0);
  EXPECT_LT(r.at("duration_s").get<double>(), 25.0);
  EXPECT_LT(r.at("path_length_m").get<double>(), 29.0);  // the goal is ~15 m away
  EXPECT_EQ(r.at("goals").at("mission_complete").get<bool>(), true);
  EXPECT_EQ(r.at("goals").at("no_collision").get<bool>(), true);
  EXPECT_EQ(r.at("nmpc_failures").get<double>(), 0.0);
}

// The campaign's short variant: one seeded forest at one density, flown with the spinning and
// the de-spun sensor as a sweep of two flights at once, aggregated per sensor; then aggregated
// again from the finished sweep folder alone (as after an MPI run), to the same figures.
TEST(NavigateExampleTest, AShortCampaignFliesBothSensorsAsASweepAndAggregates) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-navigate-campaign";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  const std::string args = "--set study=campaign --set campaign.worlds=1 --set campaign.seed_from=3 "
                           "--set campaign.densities_trees_per_m2=[0.1] --set campaign.jobs=2 "
                           "--set mission.forest_goals_xy_m=[20,30] --set mission.timeout_s=40 --out " +
                           out.string();
  ASSERT_EQ(RunStudy(args, out / "log.txt"), 0) << ReadFile(out / "log.txt");
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  for (const char* sensor : {"spinning", "despun"}) {
    const auto& d = r.at("campaign").at(sensor).at("d0_10");
    EXPECT_EQ(d.at("runs").get<int>(), 1) << sensor;
    EXPECT_EQ(d.at("crashed").get<int>(), 0) << sensor;
    // Forest seed 3 with a goal 15 m east: both reach it without collision (measured spinning:
    // 12.5 s, 0.55 m of clearance).
    EXPECT_EQ(d.at("success_rate").get<double>(), 1.0) << sensor;
    EXPECT_EQ(d.at("collisions").get<int>(), 0) << sensor;
    EXPECT_GT(d.at("worst_min_clearance_m").get<double>(), 0.2) << sensor;
    EXPECT_LT(d.at("worst_ate_rmse_m").get<double>(), 0.02) << sensor;
    EXPECT_TRUE(std::filesystem::exists(out / r.at("campaign").at(sensor).at("worst_run").get<std::string>() /
                                        "results.json"));
  }
  EXPECT_TRUE(r.at("goals").at("success_rate_at_least_95_pct").get<bool>());
  for (const char* f : {"success_vs_density.csv", "top_view_worst_spinning.csv", "top_view_worst_despun.csv",
                        "campaign_sweep.yaml", "sweep/sweep.csv", "sweep/summary.json"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
  // Aggregating the finished sweep folder flies nothing and gives the same figures.
  const auto again = out / "again";
  std::filesystem::create_directories(again);
  ASSERT_EQ(RunStudy("--set study=campaign --set campaign.worlds=1 --set campaign.seed_from=3 "
                     "--set campaign.densities_trees_per_m2=[0.1] --set mission.forest_goals_xy_m=[20,30] "
                     "--set mission.timeout_s=40 --set campaign.sweep_dir=" + (out / "sweep").string() +
                         " --out " + again.string(),
                     again / "log.txt"),
            0)
      << ReadFile(again / "log.txt");
  std::ifstream in2(again / "results.json");
  const auto r2 = nlohmann::json::parse(in2);
  EXPECT_EQ(r2.at("campaign").at("spinning").at("d0_10").at("median_duration_s"),
            r.at("campaign").at("spinning").at("d0_10").at("median_duration_s"));
  EXPECT_EQ(r2.at("campaign").at("despun").at("d0_10").at("median_min_clearance_m"),
            r.at("campaign").at("despun").at("d0_10").at("median_min_clearance_m"));
}

TEST(NavigateExampleTest, AShortGarageSegmentOnTheLioStaysUnderTheAteBound) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-navigate-test";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  // The oracle's route, with the onboard map on: it reads the LIO's frames and changes nothing
  // in the flight.
  ASSERT_EQ(RunStudy("--set mission.planner=oracle --set mission.max_time_s=15 --set onboard_map.enabled=true --out " +
                         out.string(),
                     out / "log.txt"),
            0)
      << ReadFile(out / "log.txt");
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  EXPECT_EQ(r.at("estimator").get<std::string>(), "lio");
  EXPECT_EQ(r.at("scene").get<std::string>(), "garage");
  // Bounds at about twice (half, for what must stay high) the measured figures. This run
  // (seed 1) measured ATE 0.00614 m, max tracking error 0.0147 m, clearance 1.191 m, 73,150 map
  // points, the same on three runs on a loaded 2-core machine (the slowest NMPC solve, 112 ms,
  // is under the 0.5 s limit; the LIO has no wall-clock limit); seeds 2 and 3: ATE 0.0125 /
  // 0.0047 m, max tracking 0.0197 / 0.0087 m, 73,566 / 76,294 points. The mission's goal is
  // an ATE of at most 0.05 m.
  EXPECT_LT(r.at("ate_rmse_m").get<double>(), 0.013);
  EXPECT_GT(r.at("ate_rmse_m").get<double>(), 0.0);
  EXPECT_LT(r.at("max_tracking_error_m").get<double>(), 0.03);
  EXPECT_GT(r.at("min_clearance_m").get<double>(), 0.6);
  // The reference's length over the 13 s flown after the 2 s hover: an input (MINCO through
  // the configured waypoints at the speed limits), 10.068 m.
  EXPECT_NEAR(r.at("path_length_m").get<double>(), 10.068, 0.01);
  // 15 s of 10 Hz frames, the last one not complete at the end: 149, none too late.
  EXPECT_EQ(r.at("lio_frames").get<double>(), 149.0);
  EXPECT_EQ(r.at("lio_frames_skipped").get<double>(), 0.0);
  EXPECT_GT(r.at("map_points").get<double>(), 36000.0);
  EXPECT_GT(r.at("lio_ms").at("median").get<double>(), 0.0);
  EXPECT_EQ(r.at("nmpc_failures").get<double>(), 0.0);
  // The onboard map, judged against the true garage (measured: 149 frames, 25,076 occupied
  // voxels, all within 0.3 m of a true surface, insertion median 4.6 ms).
  const auto& map = r.at("onboard_map");
  EXPECT_EQ(map.at("frames").get<double>(), 149.0);
  EXPECT_GT(map.at("occupied_voxels").get<double>(), 12000.0);
  EXPECT_GT(map.at("on_true_surface_fraction").get<double>(), 0.98);
  EXPECT_GT(map.at("insert_ms").at("median").get<double>(), 0.0);
  for (const char* f : {"trajectories.csv", "top_view.csv", "map.ply"}) {
    EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
  }
}

// A run cut before the trajectory starts has no path: no drift figure (a ratio over ~0 m),
// and a shortened run assesses none of the mission's goals.
TEST(NavigateExampleTest, AShortRunReportsNoDriftAndAssessesNoGoal) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-navigate-short";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  ASSERT_EQ(RunStudy("--set mission.planner=oracle --set mission.max_time_s=1 --out " + out.string(), out / "log.txt"),
            0)
      << ReadFile(out / "log.txt");
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  EXPECT_TRUE(r.at("truncated").get<bool>());
  EXPECT_EQ(r.at("path_length_m").get<double>(), 0.0);
  EXPECT_EQ(r.at("duration_s").get<double>(), 0.0);
  EXPECT_TRUE(r.at("drift_pct").is_null());
  EXPECT_TRUE(r.at("max_tracking_error_m").is_null());  // no sample after the trajectory's start
  for (const auto& [goal, value] : r.at("goals").items()) EXPECT_TRUE(value.is_null()) << goal;
}

TEST(NavigateExampleTest, ABadSceneOrEstimatorIsNamedAndExitsWithStatusTwo) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-navigate-bad";
  std::filesystem::create_directories(out);
  EXPECT_EQ(RunStudy("--set scene.name=moon --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("scene.name"), std::string::npos) << ReadFile(out / "log.txt");
  // The onboard planner plans on the LIO's map: on the state feed it is an error naming the key.
  EXPECT_EQ(RunStudy("--set estimator=state_sensor --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("mission.planner"), std::string::npos) << ReadFile(out / "log.txt");
  EXPECT_EQ(RunStudy("--set estimator=gps --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("estimator"), std::string::npos) << ReadFile(out / "log.txt");
  EXPECT_EQ(RunStudy("--set lio.point_sigma_m=-1 --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("lio.point_sigma_m"), std::string::npos) << ReadFile(out / "log.txt");
  // The onboard map is built from the LIO's frames: on the state feed it is an error naming the key.
  EXPECT_EQ(RunStudy("--set estimator=state_sensor --set mission.planner=oracle --set onboard_map.enabled=true --out " +
                         out.string(),
                     out / "log.txt"),
            2);
  EXPECT_NE(ReadFile(out / "log.txt").find("onboard_map.enabled"), std::string::npos) << ReadFile(out / "log.txt");
  EXPECT_NE(ReadFile(out / "log.txt").find("needs estimator: lio"), std::string::npos) << ReadFile(out / "log.txt");
}

}  // namespace
