// Runs a short spinner-track (one trial, one lap, and the ablation) as a user would: the CI
// regression guard on tracking (a short lemniscate segment stays within a bound).
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_utilities/run_study.h"

namespace {

int RunStudy(const std::string& args, const std::filesystem::path& log) {
  return ::spinner::testing::RunStudyBinary("spinner-track", args, log);
}
using ::spinner::testing::ReadFile;

TEST(TrackExampleTest, OneLapOfTheLemniscateTracksWithinTheBound) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-track-test";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  ASSERT_EQ(RunStudy("--set study.trials=1 --set study.laps=1 --out " + out.string(), out / "log.txt"), 0)
      << ReadFile(out / "log.txt");
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  ASSERT_EQ(r.at("rms_error_m").size(), 1u);
  const double rms = r.at("rms_error_m").at(0).get<double>();
  const double max = r.at("max_error_m").at(0).get<double>();
  // The goal is < 0.13 m (better than the paper's best trial); a lap flies ~0.03 m.
  EXPECT_LT(rms, 0.13);
  EXPECT_GT(rms, 0.0);
  EXPECT_GE(max, rms);
  EXPECT_LT(max, 0.3);
  EXPECT_EQ(r.at("nmpc_failures").get<double>(), 0.0);
  EXPECT_EQ(r.at("paper_rms_error_m").size(), 3u);
  for (const char* k : {"median", "p99", "max"}) EXPECT_GT(r.at("nmpc_solve_ms").at(k).get<double>(), 0.0);
  // The vehicle spins while it tracks (the 30 mm plates: ~9 rad/s).
  EXPECT_GT(std::abs(r.at("mean_yaw_rate_rad_s").get<double>()), 5.0);
  // Both ablation arms are flown and reported.
  EXPECT_GT(r.at("ablation").at("nmpc_only").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(r.at("ablation").at("nmpc_indi").get<double>(), rms);
  for (const char* f : {"track.csv", "errors.csv"}) EXPECT_TRUE(std::filesystem::exists(out / f)) << f;
}

TEST(TrackExampleTest, ABadKeyIsNamedAndExitsWithStatusTwo) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-track-bad";
  std::filesystem::create_directories(out);
  EXPECT_EQ(RunStudy("--set controller.nmpc.rate_hzz=50 --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("controller.nmpc.rate_hzz"), std::string::npos) << ReadFile(out / "log.txt");
  EXPECT_EQ(RunStudy("--set controller.nmpc.rate_hz=-5 --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("controller.nmpc.rate_hz"), std::string::npos) << ReadFile(out / "log.txt");
}

}  // namespace
