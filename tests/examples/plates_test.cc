// Runs spinner-plates as a user would (a shorter flight than the default) and
// checks its results against the paper's spin rates and the output contract.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

namespace {

std::filesystem::path Binary() { return std::filesystem::path(SPINNER_BIN_DIR) / "spinner-plates"; }

int RunStudy(const std::string& args) {
  const std::string cmd = Binary().string() + " --quiet " + args + " >/dev/null 2>&1";
  const int status = std::system(cmd.c_str());
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

const std::string kShort = " --set study.duration_s=14 --set study.steady_window_s=3";

TEST(PlatesExampleTest, SteadyYawRatesMatchThePaper) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-plates-test";
  std::filesystem::remove_all(out);
  ASSERT_EQ(RunStudy("--out " + out.string() + kShort), 0);
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);
  const char* widths[] = {"20", "30", "40"};
  const double paper[] = {15.2, 9.3, 5.4};
  // The three rates are the fit's targets (calibrations), flown: measured +0.36, -0.69, +0.21 %
  // from the paper on this short flight (deterministic); tolerances 2x each.
  const double tolerance_pct[] = {0.72, 1.4, 0.42};
  // Spin-up (to 90 % of the steady rate): measured 4.12, 2.91, 2.23 s; within half and twice.
  const double spin_up_s[] = {4.12, 2.91, 2.23};
  for (int i = 0; i < 3; ++i) {
    const double rate = r.at("yaw_rate_rad_s").at(widths[i]).get<double>();
    EXPECT_NEAR(rate, paper[i], 0.01 * tolerance_pct[i] * paper[i]) << widths[i] << " mm";
    EXPECT_EQ(r.at("paper_yaw_rate_rad_s").at(widths[i]).get<double>(), paper[i]);
    const double spin_up = r.at("spin_up_time_s").at(widths[i]).get<double>();
    EXPECT_GT(spin_up, 0.5 * spin_up_s[i]) << widths[i] << " mm";
    EXPECT_LT(spin_up, 2.0 * spin_up_s[i]) << widths[i] << " mm";
  }
  // Narrower plates spin faster, and take longer to get there (less damping).
  EXPECT_GT(r["spin_up_time_s"]["20"].get<double>(), r["spin_up_time_s"]["40"].get<double>());
  // The prediction: 30 mm flown with the fit to 20 and 40 mm alone, measured 1.10 % off the
  // paper (9.197 against 9.3 rad/s); bound 2x.
  EXPECT_LE(r.at("leave_one_out_pct").get<double>(), 2.2);
  const double r25 = r.at("check_25mm").at("yaw_rate_rad_s").get<double>();
  EXPECT_GT(r25, r["yaw_rate_rad_s"]["30"].get<double>());
  EXPECT_LT(r25, r["yaw_rate_rad_s"]["20"].get<double>());
  EXPECT_TRUE(r.at("check_25mm").at("between_20_and_30").get<bool>());
  // At most two fitted coefficients, each with its meaning.
  const auto& fit = r.at("fit");
  EXPECT_GT(fit.at("crossflow_drag_coeff").get<double>(), 0.0);
  EXPECT_GT(fit.at("swirl_ratio").get<double>(), 0.0);
  EXPECT_TRUE(fit.at("meaning").contains("crossflow_drag_coeff"));
  EXPECT_TRUE(fit.at("meaning").contains("swirl_ratio"));
  // The fit reports its own convergence, not a sentinel.
  EXPECT_TRUE(fit.at("converged").get<bool>()) << fit.at("stop_reason");
  EXPECT_GT(fit.at("iterations").get<int>(), 0);
  EXPECT_LT(fit.at("iterations").get<int>(), 60);
  // It hovered at 1 m: measured 1.0049, 1.0034, 1.0029 m; tolerance 2x the largest offset.
  for (const char* w : widths) {
    EXPECT_NEAR(r["flights"][w]["final_altitude_m"].get<double>(), 1.0, 0.01) << w;
  }
  EXPECT_TRUE(std::filesystem::exists(out / "yaw_rate.csv"));
  EXPECT_TRUE(std::filesystem::exists(out / "width_sweep.csv"));
  bool yaw_figure = false;
  for (const auto& f : r.at("figures")) yaw_figure |= f.at("file") == "yaw_rate.png";
  EXPECT_TRUE(yaw_figure);
}

TEST(PlatesExampleTest, BadInputExitsWithStatus2) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-plates-bad";
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set spinner.airframe.mass_kg=-1"), 2);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set spinner.plates.widht_m=0.02"), 2);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set study.integrator=euler2"), 2);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set controller.attitude_damping=-1"), 2);
  EXPECT_EQ(RunStudy("--out " + out.string() + " --set study.widths_mm=[30.0,20.0,40.0]"), 2);
  EXPECT_EQ(RunStudy("--help"), 0);
}

}  // namespace
