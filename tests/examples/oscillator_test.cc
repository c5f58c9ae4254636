// Runs the main example as a user would and checks its figures against the
// closed forms (and its error handling against the output contract).
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

std::filesystem::path Binary() { return std::filesystem::path(SPINNER_BIN_DIR) / "spinner-oscillator"; }

int RunExample(const std::string& args) {
  const std::string cmd = Binary().string() + " --quiet " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

TEST(OscillatorExampleTest, FiguresMatchTheory) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-oscillator-test";
  std::filesystem::remove_all(out);
  ASSERT_EQ(RunExample("--out " + out.string()), 0);
  std::ifstream in(out / "results.json");
  const auto results = nlohmann::json::parse(in);
  // RK4 at h = 1 ms against the closed form: measured 1.50e-10 m (deterministic); bound 2x.
  EXPECT_LT(results.at("max_abs_error_vs_analytic").get<double>(), 3e-10);
  // Closed loop: m = 1, k + kp = 139.48, c + kd = 12.4 -> zeta = 0.525, wn = 11.81 rad/s.
  const double wn = std::sqrt(39.47841760435743 + 100.0);
  const double zeta = 12.4 / (2.0 * wn);
  const double overshoot = std::exp(-zeta * M_PI / std::sqrt(1.0 - zeta * zeta));
  // The 10 ms sample-and-hold adds delay, hence some extra overshoot: measured 0.1487 against
  // the continuous loop's 0.1440 (+0.0046); bound 2x the difference.
  EXPECT_NEAR(results.at("overshoot").get<double>(), overshoot, 0.0095);
  // 2 % settling: measured 0.6426 s against 4 / (zeta wn) = 0.6452 s (-0.0026); bound 2x.
  EXPECT_NEAR(results.at("settling_time_s").get<double>(), 4.0 / (zeta * wn), 0.005);
  EXPECT_NEAR(results.at("closed_loop").at("final_position_m").get<double>(), 0.5, 1e-6);
  EXPECT_EQ(results.at("closed_loop").at("control_updates").get<int>(), 500);
  EXPECT_TRUE(std::filesystem::exists(out / "open_loop.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "closed_loop.csv"));
}

TEST(OscillatorExampleTest, BadInputExitsWithStatus2) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-oscillator-bad";
  EXPECT_EQ(RunExample("--out " + out.string() + " --set plant.mas_kg=2"), 2);
  EXPECT_EQ(RunExample("--out " + out.string() + " --set plant.mass_kg=-1"), 2);
  EXPECT_EQ(RunExample("--out " + out.string() + " --set plant.mass_kg=abc"), 2);
  EXPECT_EQ(RunExample("--bogus"), 2);
  EXPECT_EQ(RunExample("--help"), 0);
}

}  // namespace
