// The FoV metrics on synthetic beams with known answers.
#include "examples/support/fov_metrics.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "spinner/physics/scene.h"
#include "spinner/systems/sensors/lidar.h"

namespace spinner::examples {
namespace {

constexpr double kDeg = 3.14159265358979323846 / 180.0;

DirectionSample At(float t, double az_deg, double el_deg) {
  return {t, static_cast<float>(std::cos(el_deg * kDeg) * std::cos(az_deg * kDeg)),
          static_cast<float>(std::cos(el_deg * kDeg) * std::sin(az_deg * kDeg)),
          static_cast<float>(std::sin(el_deg * kDeg))};
}

TEST(FovMetricsTest, VerticalFovAndCoverageOfAKnownBand) {
  // A band -7..52 deg sampled densely in [0, 0.1) s, and a wider one later.
  std::vector<DirectionSample> dirs;
  for (int a = 0; a < 360; ++a) {
    for (int e = -7; e <= 52; ++e) dirs.push_back(At(0.05f, a + 0.5, e));
    dirs.push_back(At(0.5f, a + 0.5, 80.0));  // outside the window
  }
  std::vector<double> by_bin;
  EXPECT_NEAR(CalcVerticalFovPerDirection(dirs, 0.1, 2.0, &by_bin), 59.0, 1e-4);
  EXPECT_EQ(by_bin.size(), 180u);
  EXPECT_NEAR(CalcVerticalFovPerDirection(dirs, 1.0, 2.0), 87.0, 1e-4);
  const EqualAreaSphereGrid grid(1000);
  const auto first = CalcFirstHitTimes(grid, dirs);
  // The band holds (sin 52 + sin 7) / 2 = 45.5 % of the sphere; cells on its edges add some.
  EXPECT_NEAR(CalcCoverageAt(first, 0.1), 0.455, 0.04);
  EXPECT_GT(CalcCoverageAt(first, 1.0), CalcCoverageAt(first, 0.1));
  EXPECT_EQ(CalcCoverageAt(first, 0.0), 0.0);
}

TEST(FovMetricsTest, AnalyticStaticFovAndDutyCycle) {
  EXPECT_NEAR(CalcAnalyticStaticVerticalFov(0.0, -7.0, 52.0), 59.0, 1e-9);
  EXPECT_NEAR(CalcAnalyticStaticVerticalFov(15.0, -7.0, 52.0), 60.428, 1e-3);
  // A level sensor: duty 1 inside -7..52, 0 outside, at every azimuth.
  physics::Scene scene;
  physics::TriangleMesh m{"t", {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{0, 1, 2}}, 0.5f};
  scene.AddMesh(m);
  scene.Commit();
  systems::LidarParams p;
  p.q_BS = Eigen::Quaterniond::Identity();
  const systems::Lidar lidar(scene, p);
  const DutyCycle duty = CalcDutyCycle(lidar, {Eigen::Matrix3d::Identity()}, 1.0, 2.0);
  ASSERT_EQ(duty.elevation_deg.size(), 181u);
  for (size_t i = 0; i < duty.elevation_deg.size(); ++i) {
    const double e = duty.elevation_deg[i];
    if (e == -7.0 || e == 52.0) continue;  // on the band's edge: round-off decides
    const double expected = (e > -7.0 && e < 52.0) ? 1.0 : 0.0;
    EXPECT_NEAR(duty.mean[i], expected, 1e-12) << e;
    EXPECT_EQ(duty.worst[i], duty.best[i]);
  }
}

}  // namespace
}  // namespace spinner::examples
