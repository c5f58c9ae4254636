// Runs spinner-gust as a user would, on a short variant (8 s, the fan on at 2 s), and checks
// the output contract: every results.json key, finite values, the gust pushes the vehicle
// further than still air, no NMPC failures; that study.still_air=false flies the same gusted
// flight alone; and that a bad key exits with status 2, naming it.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_utilities/run_study.h"

namespace {

int RunStudy(const std::string& args, const std::filesystem::path& log = "/dev/null") {
  return ::spinner::testing::RunStudyBinary("spinner-gust", args, log);
}
using ::spinner::testing::ReadFile;

// The NMPC's per-solve CPU limit is lifted (default: one period) so that the failure count
// checks convergence, not how loaded the CI machine is.
const std::string kShort =
    " --set study.duration_s=8 --set study.gust_on_s=2 --set controller.nmpc.max_solve_time_s=0.2";

void ExpectFiniteNumbers(const nlohmann::json& j, const std::string& path) {
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it) ExpectFiniteNumbers(*it, path + "." + it.key());
  } else if (j.is_array()) {
    for (size_t i = 0; i < j.size(); ++i) ExpectFiniteNumbers(j[i], path + "[" + std::to_string(i) + "]");
  } else if (j.is_number()) {
    EXPECT_TRUE(std::isfinite(j.get<double>())) << path;
  }
}

// With study.still_air=false, the same short run flies only the gusted flight; `both` is the
// results of the run with both flights.
void ExpectOnlyTheSameGustedFlight(const nlohmann::json& both) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-gust-no-still-air";
  std::filesystem::remove_all(out);
  ASSERT_EQ(RunStudy("--out " + out.string() + kShort + " --set study.still_air=false"), 0);
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  ASSERT_TRUE(both.contains("still_air"));
  EXPECT_FALSE(r.contains("still_air"));
  EXPECT_FALSE(r.at("flights").contains("still_air"));
  EXPECT_TRUE(r.at("flights").contains("gust"));
  EXPECT_FALSE(r.at("setup").at("still_air").get<bool>());
  EXPECT_TRUE(both.at("setup").at("still_air").get<bool>());
  ExpectFiniteNumbers(r, "");
  // The gusted flight is the same flight (same seed, same noise): it does not depend on whether
  // the still-air one is flown.
  for (const char* key : {"max_deviation_m", "mean_deviation_m", "recovery_time_s", "mean_yaw_rate_rad_s"}) {
    EXPECT_DOUBLE_EQ(r.at(key).get<double>(), both.at(key).get<double>()) << key;
  }
  EXPECT_EQ(r.at("recovered"), both.at("recovered"));
  EXPECT_EQ(r.at("flights").at("gust").at("steps"), both.at("flights").at("gust").at("steps"));
  EXPECT_EQ(r.at("flights").at("gust").at("nmpc_solves"), both.at("flights").at("gust").at("nmpc_solves"));
  EXPECT_EQ(r.at("nmpc_failures").get<long long>(), 0);
  // No still-air columns, files or series.
  std::ifstream csv(out / "gust.csv");
  std::string header;
  std::getline(csv, header);
  EXPECT_EQ(header.find("still_"), std::string::npos) << header;
  EXPECT_NE(header.find("deviation_m"), std::string::npos) << header;
  EXPECT_FALSE(std::filesystem::exists(out / "nmpc_still_air.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "nmpc_gust.csv"));
  ASSERT_EQ(r.at("figures").size(), both.at("figures").size());
  for (const auto& f : r.at("figures")) {
    for (const auto& y : f.at("y")) EXPECT_EQ(y.get<std::string>().rfind("still_", 0), std::string::npos) << y;
  }
  std::filesystem::remove_all(out);
}

// One test, so that ctest (a process per test) flies the two-flight run once.
TEST(GustExampleTest, ShortGustRunWritesTheContractAndStillAirCanBeSkipped) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-gust-test";
  std::filesystem::remove_all(out);
  ASSERT_EQ(RunStudy("--out " + out.string() + kShort), 0);
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  for (const char* key : {"max_deviation_m", "mean_deviation_m", "recovery_time_s", "recovered",
                          "paper_max_deviation_m", "paper_mean_deviation_m",
                          "paper_recovery_time_s", "still_air", "nmpc_failures", "nmpc_solve_ms",
                          "mean_yaw_rate_rad_s", "wall_s"}) {
    EXPECT_TRUE(r.contains(key)) << key;
  }
  for (const char* key : {"max_deviation_m", "mean_deviation_m"}) {
    EXPECT_TRUE(r.at("still_air").contains(key)) << "still_air." << key;
  }
  for (const char* key : {"median", "p99", "max"}) {
    EXPECT_TRUE(r.at("nmpc_solve_ms").contains(key)) << "nmpc_solve_ms." << key;
  }
  ExpectFiniteNumbers(r, "");
  EXPECT_EQ(r.at("paper_max_deviation_m").get<double>(), 0.31);
  EXPECT_EQ(r.at("paper_mean_deviation_m").get<double>(), 0.12);
  EXPECT_EQ(r.at("paper_recovery_time_s").get<double>(), 12.0);

  const double max_m = r.at("max_deviation_m").get<double>();
  const double mean_m = r.at("mean_deviation_m").get<double>();
  const double still_max = r.at("still_air").at("max_deviation_m").get<double>();
  const double still_mean = r.at("still_air").at("mean_deviation_m").get<double>();
  // Bounds at about twice (or, for the push, half) the measured figures. This run (seed 1)
  // measured max 0.1561 m, mean 0.0454 m, still air max 0.0480 m, mean 0.0282 m, the same on
  // three runs on a loaded 2-core machine (the slowest solve, 128 ms, is under the 0.2 s limit);
  // seeds 2 and 3: max 0.120 / 0.114, mean 0.072 / 0.057, still max 0.061 / 0.040, still mean
  // 0.043 / 0.025 m.
  EXPECT_GT(max_m, still_max);
  EXPECT_GT(mean_m, still_mean);
  EXPECT_GT(max_m, 0.08);   // the fan does push it
  EXPECT_LT(max_m, 0.31);   // and it stays in control
  EXPECT_LT(mean_m, 0.09);
  EXPECT_LT(still_max, 0.1);
  EXPECT_LT(still_mean, 0.056);
  EXPECT_GE(max_m, mean_m);
  EXPECT_EQ(r.at("nmpc_failures").get<long long>(), 0);
  EXPECT_GT(r.at("nmpc_solve_ms").at("max").get<double>(), 0.0);
  // It spins, faster in the jet than in still air: measured 9.434 against 9.263 rad/s (seeds 2,
  // 3: 9.409 / 9.241, 9.407 / 9.235); the rate within 0.1 rad/s, the jet's share at least half.
  const double yaw = r.at("mean_yaw_rate_rad_s").get<double>();
  EXPECT_NEAR(yaw, 9.42, 0.1);
  EXPECT_GT(yaw, r.at("still_air").at("mean_yaw_rate_rad_s").get<double>() + 0.085);
  // The recovery time is when the deviation last crosses 0.05 m, which is the state feed's own
  // noise floor (still air reaches 0.048 m here, 0.061 m on seed 2): measured 1.3 s on seed 1
  // with the deviation afterwards at most 0.0493 m, and never (the whole 6 s) on seeds 2 and 3.
  // A threshold at the noise floor cannot carry a 2x bound; only its range is checked.
  const double recovery = r.at("recovery_time_s").get<double>();
  EXPECT_GE(recovery, 0.0);
  EXPECT_LE(recovery, 6.0 + 1e-9);  // at most the gust interval
  if (!r.at("recovered").get<bool>()) {
    EXPECT_NEAR(recovery, 6.0, 1e-9);
  }

  EXPECT_TRUE(std::filesystem::exists(out / "gust.csv"));
  bool deviation_figure = false;
  for (const auto& f : r.at("figures")) deviation_figure |= f.at("file") == "deviation.png";
  EXPECT_TRUE(deviation_figure);

  ExpectOnlyTheSameGustedFlight(r);
}

TEST(GustExampleTest, BadConfigKeyExitsWithStatus2NamingIt) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-gust-bad";
  const auto err = std::filesystem::temp_directory_path() / "spinner-gust-bad.stderr";
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set study.gust_sped_m_s=4.8", err), 2);
  EXPECT_NE(ReadFile(err).find("study.gust_sped_m_s"), std::string::npos) << ReadFile(err);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set study.fan_diameter_m=-0.5", err), 2);
  EXPECT_NE(ReadFile(err).find("study.fan_diameter_m"), std::string::npos) << ReadFile(err);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set study.integrator=euler2", err), 2);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set study.still_air=maybe", err), 2);
  EXPECT_NE(ReadFile(err).find("study.still_air"), std::string::npos) << ReadFile(err);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set controller.nmpc.rate_hz=0", err), 2);
  EXPECT_NE(ReadFile(err).find("controller.nmpc.rate_hz"), std::string::npos) << ReadFile(err);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set sensors.state.sigma_position_m=-1", err), 2);
  EXPECT_NE(ReadFile(err).find("sensors.state.sigma_position_m"), std::string::npos) << ReadFile(err);
  EXPECT_EQ(RunStudy("--help"), 0);
  std::filesystem::remove(err);
}

}  // namespace
