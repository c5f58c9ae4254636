// The Mid-360's returns from the vehicle itself: the capsule and disc intersections against
// hand-computed ranges, returns on an arm that lie on its surface, the fraction of a frame on
// the default mount against an independent count of the beams that cross the vehicle, and the
// mount error moving a wall's points.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/physics/spinner_params.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/sensors/lidar_self_returns.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

constexpr double kPi = 3.14159265358979323846;

/// SPINNER's arms and rotors (physics::SpinnerParams' defaults).
LidarSelfReturnParams Spinner() {
  const physics::SpinnerParams v;
  LidarSelfReturnParams s;
  s.enabled = true;
  for (const Eigen::Vector2d& xy : v.rotor_xy_m) s.hubs_B_m.emplace_back(xy.x(), xy.y(), v.hub_height_m);
  s.rotor_radius_m = v.rotor_radius_m;
  return s;
}

physics::Scene Box(double a) {
  physics::Scene scene;
  const Eigen::Vector3f c[8] = {{-1, -1, -1}, {1, -1, -1}, {1, 1, -1}, {-1, 1, -1},
                                {-1, -1, 1},  {1, -1, 1},  {1, 1, 1},  {-1, 1, 1}};
  physics::TriangleMesh m{"box", {}, {}, 0.8f};
  for (const Eigen::Vector3f& v : c) m.vertices.push_back(static_cast<float>(a) * v);
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {4, 6, 5}, {4, 7, 6}, {0, 4, 5}, {0, 5, 1},
                 {1, 5, 6}, {1, 6, 2}, {2, 6, 7}, {2, 7, 3}, {3, 7, 4}, {3, 4, 0}};
  scene.AddMesh(std::move(m));
  scene.Commit();
  return scene;
}

/// Distance from p to the segment a -> b.
double SegmentDistance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  const Eigen::Vector3d ab = b - a;
  const double s = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (a + s * ab - p).norm();
}

TEST(LidarSelfReturnsTest, CapsuleAndDiscRangesAreTheHandComputedOnes) {
  const LidarSelfReturnParams s = Spinner();
  const double none[3] = {1.0, 1.0, 1.0}, all[3] = {0.0, 0.0, 0.0};
  // Straight down onto arm 0 (x = 0.06, on the CoM -> hub 0 segment at z = 0.03): its top at z = 0.038.
  EXPECT_NEAR(IntersectSelf(s, {0.06, 0.0, 0.1}, {0, 0, -1}, none), 0.1 - 0.038, 1e-12);
  // Along arm 0 from behind the CoM axis: arms 1 and 2 (towards (-0.063, +/-0.108)) come first,
  // where the line y = 0 enters their tubes, |x| sin(angle to the arm) = r_a.
  const double sin_arm = 0.108 / std::hypot(0.063, 0.108);
  EXPECT_NEAR(IntersectSelf(s, {-0.2, 0.0, 0.03}, {1, 0, 0}, none), 0.2 - 0.008 / sin_arm, 1e-12);
  // Along the arm alone: its rounded end at x = -0.008.
  EXPECT_NEAR(IntersectArm({0, 0, 0.03}, {0.125, 0, 0.03}, 0.008, {-0.2, 0.0, 0.03}, {1, 0, 0}), 0.192, 1e-12);
  // Beside the arm, down through rotor 0's disc (x = 0.15, y = 0.03): a blade or nothing.
  EXPECT_NEAR(IntersectSelf(s, {0.15, 0.03, 0.1}, {0, 0, -1}, all), 0.07, 1e-12);
  EXPECT_TRUE(std::isinf(IntersectSelf(s, {0.15, 0.03, 0.1}, {0, 0, -1}, none)));
  // Outside every disc and arm.
  EXPECT_TRUE(std::isinf(IntersectSelf(s, {0.3, 0.3, 0.1}, {0, 0, -1}, all)));
  // Upwards from above the rotor plane: nothing.
  EXPECT_TRUE(std::isinf(IntersectSelf(s, {0.15, 0.03, 0.1}, {0, 0, 1}, all)));
}

TEST(LidarSelfReturnsTest, ReturnsOnAnArmLieOnItsSurfaceAtItsDistance) {
  // A level sensor at the rotor plane's height, 0.2 m behind the CoM axis, looking along arm 0.
  const physics::Scene scene = Box(10.0);
  LidarParams p;
  p.q_BS = Eigen::Quaterniond::Identity();
  p.p_BS_m = Eigen::Vector3d(-0.2, 0.0, 0.03);
  p.range_noise_m = 0.0;
  p.dropout_probability = 0.0;
  p.self_returns = Spinner();
  p.self_returns.blade_fraction = 0.0;  // the arms alone
  const Lidar lidar(scene, p);
  std::vector<Eigen::Isometry3d> poses(21, Eigen::Isometry3d::Identity());
  PointCloud cloud;
  lidar.CastFrame(0, poses, &cloud);
  int on_arm = 0;
  double nearest = 1e9;
  for (const LidarPoint& q : cloud.points) {
    const Eigen::Vector3d p_B = p.p_BS_m + Eigen::Vector3d(q.x, q.y, q.z);
    if (p_B.norm() > 1.0) continue;  // the box
    ++on_arm;
    double d = 1e9;
    for (const Eigen::Vector3d& c : p.self_returns.hubs_B_m) d = std::min(d, SegmentDistance(p_B, {0, 0, c.z()}, c));
    EXPECT_NEAR(d, 0.008, 2e-6);  // on an arm's surface (float points)
    nearest = std::min(nearest, (p_B - p.p_BS_m).norm());
  }
  EXPECT_EQ(on_arm, cloud.num_self_returns);
  EXPECT_GT(on_arm, 20);
  // The nearest return is the arms' closest approach to the sensor, less their radius (arms 1
  // and 2, 0.173 m away at their nearest).
  double closest = 1e9;
  for (const Eigen::Vector3d& c : p.self_returns.hubs_B_m) {
    closest = std::min(closest, SegmentDistance(p.p_BS_m, {0, 0, c.z()}, c) - 0.008);
  }
  EXPECT_NEAR(nearest, closest, 1e-3);
  std::printf("self returns on the arms: %d of %lld pulses\n", on_arm, static_cast<long long>(cloud.num_emitted));
}

TEST(LidarSelfReturnsTest, TheFractionOfAFrameOnTheDefaultMountIsTheBeamsThatCrossTheVehicle) {
  // The paper's mount (0.08 m above the CoM, 15 deg down) in a 10 m box, hovering level. The
  // expectation, counted independently from the pattern: each beam whose ray comes within r_a of
  // an arm segment returns from it; one that crosses a rotor disc (and no arm before) returns
  // from a blade with probability f; then range_min_m and the 0.5 % dropouts.
  const physics::Scene scene = Box(10.0);
  LidarParams p;
  p.self_returns = Spinner();
  p.range_noise_m = 0.0;
  const Lidar lidar(scene, p);
  std::vector<Eigen::Isometry3d> poses(21, Eigen::Isometry3d::Identity());
  PointCloud cloud;
  const int frames = 5;
  long long self = 0, emitted = 0;
  double expected = 0.0, variance = 0.0;
  std::vector<Eigen::Vector3f> dirs;
  const Eigen::Isometry3d X_BS = lidar.X_BS();
  for (int k = 0; k < frames; ++k) {
    lidar.CastFrame(k, poses, &cloud);
    self += cloud.num_self_returns;
    emitted += cloud.num_emitted;
    // The self returns are the points nearer than the box, and all nearer than the LIO's 0.4 m.
    int near = 0;
    for (const LidarPoint& q : cloud.points) {
      const double r = Eigen::Vector3d(q.x, q.y, q.z).norm();
      if (r < 1.0) {
        ++near;
        EXPECT_LT(r, 0.4);
      }
    }
    EXPECT_EQ(near, cloud.num_self_returns);
    lidar.CalcBeamDirections(static_cast<std::int64_t>(k) * lidar.pulses_per_frame(), lidar.pulses_per_frame(), &dirs);
    for (const Eigen::Vector3f& d_S : dirs) {
      const Eigen::Vector3d o = X_BS.translation(), d = X_BS.linear() * d_S.cast<double>();
      // Arms: the closest approach of the ray to each segment, sampled finely along the ray.
      double arm = 1e9;
      for (const Eigen::Vector3d& c : p.self_returns.hubs_B_m) {
        for (double t = 0.0; t < 0.4; t += 2e-4) {
          if (SegmentDistance(o + t * d, Eigen::Vector3d(0, 0, c.z()), c) <= 0.008) {
            arm = std::min(arm, t);
            break;
          }
        }
      }
      double disc = 1e9;
      for (const Eigen::Vector3d& c : p.self_returns.hubs_B_m) {
        const double t = (c.z() - o.z()) / d.z();
        if (t > 0.0 && (o + t * d - c).head<2>().norm() <= p.self_returns.rotor_radius_m) disc = std::min(disc, t);
      }
      const double f = p.self_returns.blade_fraction, r_min = p.range_min_m;
      double prob = 0.0;  // a blade or an arm nearer than range_min_m blocks the ray
      if (arm < 1e9 && disc < arm) {
        prob = f * (disc >= r_min ? 1.0 : 0.0) + (1.0 - f) * (arm >= r_min ? 1.0 : 0.0);
      } else if (arm < 1e9) {
        prob = arm >= r_min ? 1.0 : 0.0;
      } else if (disc < 1e9) {
        prob = f * (disc >= r_min ? 1.0 : 0.0);
      }
      prob *= 1.0 - p.dropout_probability;
      expected += prob;
      variance += prob * (1.0 - prob);
    }
  }
  const double fraction = static_cast<double>(self) / static_cast<double>(emitted);
  std::printf("self returns: %lld of %lld pulses (%.4f %%), expected %.1f +/- %.1f\n", self, emitted,
              100.0 * fraction, expected, std::sqrt(variance));
  // 5 sigma of the blade draws, plus the sampled arm test's resolution (a few beams).
  EXPECT_NEAR(static_cast<double>(self), expected, 5.0 * std::sqrt(variance) + 0.01 * expected + 3.0);
  // On this mount only rotor 0 and its arm are in view (x_S points 15 deg down towards +x_B);
  // the fraction is small but not nil.
  EXPECT_GT(fraction, 1e-4);
  EXPECT_LT(fraction, 0.02);
}

TEST(LidarSelfReturnsTest, TheMountErrorMovesAWallsPointsByTheError) {
  // A wall x = 5 m ahead of a level sensor: with the housing rotated by a yaw error e about z_S
  // and moved by dx along x_S, the points (read with the nominal mount) are the wall seen
  // from the true one: each point p_S put in B with the nominal mount misses the wall by the error.
  physics::Scene wall;
  physics::TriangleMesh m{"wall", {}, {}, 0.8f};
  m.vertices = {{5, -50, -50}, {5, 50, -50}, {5, 50, 50}, {5, -50, 50}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  wall.AddMesh(std::move(m));
  wall.Commit();
  LidarParams p;
  p.q_BS = Eigen::Quaterniond::Identity();
  p.p_BS_m.setZero();
  p.range_noise_m = 0.0;
  p.dropout_probability = 0.0;
  const double e = 1.0 * kPi / 180.0, dx = 0.01;
  p.extrinsic_error_rad = Eigen::Vector3d(0, 0, e);
  p.extrinsic_error_m = Eigen::Vector3d(dx, 0, 0);
  const Lidar lidar(wall, p);
  EXPECT_TRUE(lidar.X_BS_nominal().isApprox(Eigen::Isometry3d::Identity()));
  EXPECT_NEAR(lidar.X_BS().translation().x(), dx, 1e-15);
  std::vector<Eigen::Isometry3d> poses(21, Eigen::Isometry3d::Identity());
  PointCloud cloud;
  lidar.CastFrame(0, poses, &cloud);
  ASSERT_GT(cloud.size(), 1000);
  const Eigen::Isometry3d X_true = lidar.X_BS();
  for (const LidarPoint& q : cloud.points) {
    const Eigen::Vector3d s(q.x, q.y, q.z);
    EXPECT_NEAR((X_true * s).x(), 5.0, 2e-5);  // the true mount puts them on the wall
    // The nominal one puts them where the error moves them back: rotated by -e, shifted by -dx.
    const Eigen::Vector3d expected = Eigen::AngleAxisd(-e, Eigen::Vector3d::UnitZ()) * (X_true * s - Eigen::Vector3d(dx, 0, 0));
    EXPECT_LT((lidar.X_BS_nominal() * s - expected).norm(), 2e-5);
  }
}

TEST(LidarSelfReturnsTest, BadSelfReturnParametersAreNamed) {
  const physics::Scene scene = Box(10.0);
  LidarParams p;
  p.self_returns = Spinner();
  p.self_returns.blade_fraction = 1.5;
  EXPECT_MESSAGE(Lidar(scene, p), "self_returns.blade_fraction", "[0, 1]");
  p.self_returns = Spinner();
  p.self_returns.arm_radius_m = 0.0;
  EXPECT_MESSAGE(Lidar(scene, p), "self_returns.arm_radius_m", "positive");
  p = LidarParams{};
  p.extrinsic_error_rad = Eigen::Vector3d(4.0, 0.0, 0.0);
  EXPECT_MESSAGE(Lidar(scene, p), "extrinsic_error_rad", "pi");
}

}  // namespace
}  // namespace spinner::systems
