// Runs a short spinner-fov (2 s in the garage instead of 10) as a user would,
// and checks its figures against the paper and the geometry.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "tests/test_utilities/run_study.h"

namespace {

int RunStudy(const std::string& args, const std::filesystem::path& log) {
  return ::spinner::testing::RunStudyBinary("spinner-fov", args, log);
}

using ::spinner::testing::ReadFile;

TEST(FovExampleTest, SpinningWidensTheFieldOfView) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-fov-test";
  std::filesystem::remove_all(out);
  std::filesystem::create_directories(out);
  ASSERT_EQ(RunStudy("--set garage.duration_s=2 --out " + out.string(), out / "log.txt"), 0) << ReadFile(out / "log.txt");
  std::ifstream in(out / "results.json");
  const auto r = nlohmann::json::parse(in);

  // The paper's figures: 59 deg static, 89 deg (-22..67) tilted and spinning -- the sensor's
  // -7..+52 deg band, and that band widened by the 15 deg tilt on each side. Tolerances are
  // about twice the measured distance from these closed forms (the same on seeds 1-3, the
  // figures deterministic per seed): static 58.989 deg, spinning 88.731 deg, envelope
  // -21.99996..66.9974 deg.
  EXPECT_NEAR(r.at("vertical_fov_deg").at("static").get<double>(), 59.0, 0.025);
  EXPECT_NEAR(r.at("vertical_fov_deg").at("spinning").get<double>(), 89.0, 0.55);
  EXPECT_NEAR(r.at("elevation_envelope_deg").at("min").get<double>(), -22.0, 1e-4);
  EXPECT_NEAR(r.at("elevation_envelope_deg").at("max").get<double>(), 67.0, 0.005);
  // A static tilted sensor's band is wider than 59 deg at the azimuths across the
  // tilt (61.9 deg): the study measures the geometric mean, 60.43 deg (measured 60.578).
  const double tilted = r.at("vertical_fov_deg").at("static_tilted").get<double>();
  EXPECT_NEAR(tilted, r.at("vertical_fov_analytic_deg").at("static_tilted").get<double>(), 0.3);
  EXPECT_NEAR(r.at("vertical_fov_analytic_deg").at("static_tilted").get<double>(), 60.43, 0.01);

  // Sphere coverage, keyed by configuration and time: spinning sees more, and sooner the faster.
  const auto& cov = r.at("sphere_coverage");
  for (const char* config : {"static", "static_tilted", "spinning_5.4", "spinning_9.3", "spinning_15.2"}) {
    double last = 0.0;
    for (const char* t : {"0.1", "0.5", "1", "2"}) {
      const double c = cov.at(config).at(t).get<double>();
      EXPECT_GE(c, last) << config << " " << t;
      EXPECT_LE(c, 1.0);
      last = c;
    }
  }
  // The band's share of the sphere: (sin 52 + sin 7) / 2 = 45.5 % static; (sin 67 + sin 22) / 2 = 64.8 % swept.
  // Measured 0.4567 (+0.0017: tolerance 2x) and 0.6643 (+0.0167, the grid's cells at the band's
  // edges; tolerance 1.8x, as it was).
  EXPECT_NEAR(cov.at("static").at("2").get<double>(), 0.455, 0.0035);
  EXPECT_NEAR(cov.at("spinning_9.3").at("2").get<double>(), 0.648, 0.03);
  // The faster spin covers more in 0.5 s: measured 0.6622 against 0.6050 (1.094x); half the
  // margin over 1 kept.
  EXPECT_GT(cov.at("spinning_15.2").at("0.5").get<double>(), 1.047 * cov.at("spinning_5.4").at("0.5").get<double>());

  // The garage: spinning observes more of the surface, measured 0.334 against 0.221 (1.51x;
  // seeds 2, 3: 1.45x, 1.48x); half the margin over 1 kept.
  EXPECT_GT(r.at("garage_surface_coverage").at("spinning").get<double>(),
            1.25 * r.at("garage_surface_coverage").at("static").get<double>());
  EXPECT_GE(r.at("garage").at("floor_area_m2").get<double>(), 1000.0);

  // The figures and their data.
  ASSERT_EQ(r.at("figures").size(), 5u);
  for (const auto& fig : r.at("figures")) EXPECT_TRUE(std::filesystem::exists(out / fig.at("csv").get<std::string>()));
  EXPECT_TRUE(std::filesystem::exists(out / "garage_spinning.ply"));
  EXPECT_TRUE(std::filesystem::exists(out / "effective_config.yaml"));
}

TEST(FovExampleTest, BadConfigurationIsAOneLineErrorNamingTheKey) {
  const auto out = std::filesystem::temp_directory_path() / "spinner-fov-test-bad";
  std::filesystem::create_directories(out);
  EXPECT_EQ(RunStudy("--set sphere.duration_s=0.5 --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("sphere.duration_s"), std::string::npos) << ReadFile(out / "log.txt");
  EXPECT_EQ(RunStudy("--set lidar.tilt=3 --out " + out.string(), out / "log.txt"), 2);
  EXPECT_NE(ReadFile(out / "log.txt").find("lidar.tilt"), std::string::npos);
  std::filesystem::remove_all(out);
}

}  // namespace
