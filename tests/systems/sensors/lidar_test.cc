// The Lidar against geometry: ranges on a known plane, points on a known wall
// while spinning at 9.3 rad/s where the analytic pose at each point's time puts
// them, the field-of-view envelopes, coverage of the pattern, the detection
// model, determinism.
#include "spinner/systems/sensors/lidar.h"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <set>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

physics::TriangleMesh Rect(const std::string& name, const Eigen::Vector3d& corner, const Eigen::Vector3d& e1,
                           const Eigen::Vector3d& e2, float reflectivity) {
  physics::TriangleMesh m{name, {}, {}, reflectivity};
  m.vertices = {corner.cast<float>(), (corner + e1).cast<float>(), (corner + e1 + e2).cast<float>(),
                (corner + e2).cast<float>()};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

/// A closed cube of side 2a centred at the origin.
physics::Scene Room(double a, float reflectivity = 0.8f) {
  physics::Scene scene;
  const Eigen::Vector3d X = Eigen::Vector3d::UnitX() * 2 * a, Y = Eigen::Vector3d::UnitY() * 2 * a,
                        Z = Eigen::Vector3d::UnitZ() * 2 * a;
  const Eigen::Vector3d lo(-a, -a, -a), hi(a, a, a);
  scene.AddMesh(Rect("floor", lo, X, Y, reflectivity));
  scene.AddMesh(Rect("ceiling", lo + Z, X, Y, reflectivity));
  scene.AddMesh(Rect("south", lo, X, Z, reflectivity));
  scene.AddMesh(Rect("north", lo + Y, X, Z, reflectivity));
  scene.AddMesh(Rect("west", lo, Y, Z, reflectivity));
  scene.AddMesh(Rect("east", lo + X, Y, Z, reflectivity));
  scene.Commit();
  return scene;
}

/// The sensor on a PrescribedSpin body, simulated; collects every frame.
struct Rig {
  std::unique_ptr<Diagram> diagram;
  const Lidar* lidar = nullptr;
  const PrescribedSpin* body = nullptr;
  std::unique_ptr<Simulator> sim;

  Rig(const physics::Scene& scene, const LidarParams& lp, const PrescribedSpinParams& bp) {
    DiagramBuilder builder;
    body = builder.AddNamedSystem<PrescribedSpin>("body", bp);
    lidar = builder.AddNamedSystem<Lidar>("lidar", scene, lp);
    builder.Connect(body->get_pose_output_port(), lidar->get_pose_input_port());
    diagram = builder.Build();
    sim = std::make_unique<Simulator>(*diagram);
  }
  const PointCloud& cloud() const {
    return lidar->get_point_cloud_output_port().Eval<PointCloud>(
        diagram->GetSubsystemContext(*lidar, sim->get_context()));
  }
  /// Frames 0..n-1 (each cast at the end of its period).
  std::vector<PointCloud> Frames(int n) {
    std::vector<PointCloud> frames;
    for (int k = 1; k <= n; ++k) {
      sim->AdvanceTo(k * lidar->frame_period_s());
      sim->AdvancePendingEvents();
      frames.push_back(cloud());
    }
    return frames;
  }
  /// A point in W, from the analytic pose at the point's own time.
  Eigen::Vector3d World(const PointCloud& c, const LidarPoint& p) const {
    const double t = c.frame_start_time_s + p.time_offset_s;
    return body->CalcPose(t) * lidar->X_BS() * Eigen::Vector3d(p.x, p.y, p.z);
  }
};

double ElevationDeg(const Eigen::Vector3d& d) { return std::atan2(d.z(), std::hypot(d.x(), d.y())) / kDeg; }

LidarParams Level() {
  LidarParams p;
  p.q_BS = Eigen::Quaterniond::Identity();
  p.p_BS_m.setZero();
  return p;
}

TEST(LidarTest, PatternCoversTheFieldOfViewAndKeepsGrowing) {
  const physics::Scene room = Room(10.0);
  const Lidar lidar(room, Level());
  const int per_second = 200000;
  std::vector<char> cells(360 * 59, 0);
  std::vector<double> coverage;
  int covered = 0;
  double el_min = 90, el_max = -90;
  std::vector<Eigen::Vector3f> beams;
  lidar.CalcBeamDirections(0, per_second, &beams);
  for (int n : {0, 1, 255, 256, 19999, 20000, 123457}) {  // one at a time: the very same bits
    int line = -1;
    EXPECT_EQ(lidar.CalcBeamDirection(n, &line), beams[static_cast<size_t>(n)]) << n;
    EXPECT_EQ(line, n % 4);
  }
  for (int n = 0; n < per_second; ++n) {
    const Eigen::Vector3d d = beams[static_cast<size_t>(n)].cast<double>();
    ASSERT_NEAR(d.norm(), 1.0, 1e-5);
    const double el = ElevationDeg(d);
    el_min = std::min(el_min, el);
    el_max = std::max(el_max, el);
    double az = std::atan2(d.y(), d.x()) / kDeg;
    if (az < 0) az += 360;
    const int ia = std::min(359, static_cast<int>(az));
    const int ie = std::clamp(static_cast<int>(std::floor(el + 7.0)), 0, 58);
    covered += !cells[static_cast<size_t>(ia * 59 + ie)];
    cells[static_cast<size_t>(ia * 59 + ie)] = 1;
    if ((n + 1) % 20000 == 0) coverage.push_back(static_cast<double>(covered) / cells.size());
  }
  ASSERT_EQ(coverage.size(), 10u);
  for (size_t k = 1; k < coverage.size(); ++k) {
    std::printf("coverage after %zu frames: %.4f\n", k, coverage[k - 1]);
    if (coverage[k - 1] < 0.999) {
      EXPECT_GT(coverage[k], coverage[k - 1]) << k;  // until it saturates
    }
  }
  EXPECT_GT(coverage[0], 0.5);   // one frame
  EXPECT_GE(coverage[9], 0.95);  // one second: the requirement
  EXPECT_NEAR(el_min, -7.0, 0.01);
  EXPECT_NEAR(el_max, 52.0, 0.01);
  // Non-repetitive: frame 1 is not frame 0 again.
  int same = 0;
  for (int n = 0; n < 1000; ++n) {
    same += (beams[static_cast<size_t>(n)] - beams[static_cast<size_t>(n + 20000)]).norm() < 1e-3;
  }
  EXPECT_LT(same, 50);
}

TEST(LidarTest, RangesOnAKnownPlaneAreAnalytic) {
  physics::Scene floor;
  floor.AddMesh(Rect("floor", {-100, -100, 0}, {200, 0, 0}, {0, 200, 0}, 0.8f));
  floor.Commit();
  LidarParams p = Level();
  p.range_noise_m = 0.0;
  p.dropout_probability = 0.0;
  PrescribedSpinParams b;
  b.p0_m = Eigen::Vector3d(1.0, -2.0, 1.5);
  Rig rig(floor, p, b);
  const auto frames = rig.Frames(2);
  const PointCloud& c = frames[1];
  ASSERT_GT(c.size(), 1000);
  for (const LidarPoint& q : c.points) {
    const Eigen::Vector3d s(q.x, q.y, q.z);
    const double el = std::asin(s.normalized().z());
    ASSERT_LT(el, 0.0);
    const double expected = 1.5 / std::sin(-el);
    EXPECT_NEAR(s.norm(), expected, 2e-6 * expected + 1e-6);
    EXPECT_NEAR(rig.World(c, q).z(), 0.0, 2e-5 * expected);
  }
}

TEST(LidarTest, PointsOnAWallWhileSpinningLandWhereThePoseAtTheirTimePutsThem) {
  // A wall x = 6 m; the body spins at 9.3 rad/s, the sensor is tilted 15 deg and
  // offset from the spin axis.
  physics::Scene wall;
  wall.AddMesh(Rect("wall", {6, -50, -50}, {0, 100, 0}, {0, 0, 100}, 0.8f));
  wall.Commit();
  LidarParams p;
  p.p_BS_m = Eigen::Vector3d(0.10, 0.05, 0.08);
  PrescribedSpinParams b;
  b.p0_m = Eigen::Vector3d(0.0, 0.0, 1.2);
  b.yaw_rate_rad_s = 9.3;
  b.yaw0_rad = 0.3;
  for (double noise : {0.0, 0.02}) {
    p.range_noise_m = noise;
    Rig rig(wall, p, b);
    const auto frames = rig.Frames(10);
    int n = 0;
    double sum2 = 0.0, worst = 0.0, distorted = 0.0;
    for (const PointCloud& c : frames) {
      for (const LidarPoint& q : c.points) {
        const double err = rig.World(c, q).x() - 6.0;
        sum2 += err * err;
        worst = std::max(worst, std::abs(err));
        ++n;
        // The same point placed with the frame's end pose: the distortion to undo.
        const Eigen::Vector3d p_end = rig.body->CalcPose(c.frame_start_time_s + c.frame_duration_s) *
                                      rig.lidar->X_BS() * Eigen::Vector3d(q.x, q.y, q.z);
        distorted = std::max(distorted, std::abs(p_end.x() - 6.0));
      }
    }
    ASSERT_GT(n, 20000) << noise;
    if (noise == 0.0) {
      EXPECT_LT(worst, 2e-4);  // float round-off and the origin's chord (3e-5 m) only
    } else {
      // Along the beam the noise is 2 cm; across the wall it is that times cos(incidence) <= 1.
      EXPECT_LT(std::sqrt(sum2 / n), 0.02 * 1.05);
      EXPECT_GT(std::sqrt(sum2 / n), 0.02 * 0.5);
      EXPECT_LT(worst, 0.02 * 6);
    }
    EXPECT_GT(distorted, 1.0);  // 53 deg of yaw per frame
  }
}

TEST(LidarTest, StaticLevelEnvelopeIsMinus7To52) {
  const physics::Scene room = Room(15.0);
  Rig rig(room, Level(), PrescribedSpinParams{});
  const auto frames = rig.Frames(3);
  double lo = 90, hi = -90;
  for (const PointCloud& c : frames) {
    for (const LidarPoint& q : c.points) {
      const double el = ElevationDeg(rig.World(c, q));
      lo = std::min(lo, el);
      hi = std::max(hi, el);
    }
  }
  EXPECT_NEAR(lo, -7.0, 1.0);
  EXPECT_NEAR(hi, 52.0, 1.0);
  EXPECT_GE(lo, -7.0 - 1e-3);
  EXPECT_LE(hi, 52.0 + 1e-3);
}

TEST(LidarTest, TiltedAndSpinningEnvelopeIsMinus22To67) {
  const physics::Scene room = Room(15.0);
  PrescribedSpinParams b;
  b.yaw_rate_rad_s = 9.3;
  Rig rig(room, LidarParams{}, b);  // the default mount: tilted 15 deg
  const auto frames = rig.Frames(10);
  double lo = 90, hi = -90;
  for (const PointCloud& c : frames) {
    for (const LidarPoint& q : c.points) {
      // Directions from the sensor's origin at the point's time.
      const double t = c.frame_start_time_s + q.time_offset_s;
      const Eigen::Isometry3d X_WS = rig.body->CalcPose(t) * rig.lidar->X_BS();
      const double el = ElevationDeg(X_WS.linear() * Eigen::Vector3d(q.x, q.y, q.z));
      lo = std::min(lo, el);
      hi = std::max(hi, el);
    }
  }
  EXPECT_NEAR(lo, -22.0, 1.0);
  EXPECT_NEAR(hi, 67.0, 1.0);
}

TEST(LidarTest, FramesCarryTheirTimes) {
  const physics::Scene room = Room(10.0);
  Rig rig(room, LidarParams{}, PrescribedSpinParams{});
  rig.sim->AdvanceTo(0.05);
  EXPECT_EQ(rig.cloud().frame_index, -1);
  EXPECT_TRUE(rig.cloud().empty());
  const auto frames = rig.Frames(3);
  for (int k = 0; k < 3; ++k) {
    const PointCloud& c = frames[static_cast<size_t>(k)];
    EXPECT_EQ(c.frame_index, k);
    EXPECT_NEAR(c.frame_start_time_s, 0.1 * k, 1e-12);
    EXPECT_DOUBLE_EQ(c.frame_duration_s, 0.1);
    EXPECT_EQ(c.num_emitted, 20000);
    // Closed room, bright walls: only dropouts (0.5 %) are missing.
    EXPECT_GT(c.size(), 20000 * 0.985);
    EXPECT_LT(c.size(), 20000);
    float last = -1.0f;
    std::set<int> lines;
    for (const LidarPoint& q : c.points) {
      EXPECT_GE(q.time_offset_s, last);
      last = q.time_offset_s;
      lines.insert(q.line);
      EXPECT_EQ(q.reflectivity, 120);  // 150 * 0.8
    }
    EXPECT_LT(last, 0.1f);
    EXPECT_EQ(lines.size(), 4u);
  }
}

TEST(LidarTest, DetectionRangeDependsOnReflectivityAndNoiseHasItsSigma) {
  // Walls 50 m away: beyond 40 m at 10 %, within the 67 m at 80 %.
  LidarParams p = Level();
  p.dropout_probability = 0.0;
  for (float rho : {0.1f, 0.8f}) {
    physics::Scene far;
    far.AddMesh(Rect("far", {50, -5, -5}, {0, 10, 0}, {0, 0, 10}, rho));
    far.Commit();
    Rig rig(far, p, PrescribedSpinParams{});
    const auto frames = rig.Frames(1);
    if (rho < 0.5f) {
      EXPECT_EQ(frames[0].size(), 0);
    } else {
      EXPECT_GT(frames[0].size(), 10);
    }
  }
  // A wall at 10 m: range residuals have sigma 2 cm; dropouts at their rate.
  physics::Scene near;
  near.AddMesh(Rect("near", {10, -30, -30}, {0, 60, 0}, {0, 0, 60}, 0.5f));
  near.Commit();
  p.dropout_probability = 0.05;
  Rig rig(near, p, PrescribedSpinParams{});
  const auto frames = rig.Frames(5);
  // Within 45 deg of the wall's normal every beam is detected (range <= 17.3 m, cos >= 0.58).
  auto in_cone = [](const Eigen::Vector3d& d) {
    return d.x() > 0 && std::abs(d.y()) < d.x() && std::abs(d.z()) < d.x();
  };
  double sum = 0, sum2 = 0;
  int n = 0;
  long emitted_at_wall = 0;
  for (const PointCloud& c : frames) {
    for (const LidarPoint& q : c.points) {
      const Eigen::Vector3d s(q.x, q.y, q.z);
      if (!in_cone(s)) continue;
      const double truth = 10.0 / s.normalized().x();
      const double e = s.norm() - truth;
      sum += e;
      sum2 += e * e;
      ++n;
    }
  }
  std::vector<Eigen::Vector3f> beams;
  rig.lidar->CalcBeamDirections(0, 5 * 20000, &beams);
  for (const Eigen::Vector3f& d : beams) emitted_at_wall += in_cone(d.cast<double>());
  ASSERT_GT(n, 10000);
  EXPECT_NEAR(sum / n, 0.0, 0.001);
  EXPECT_NEAR(std::sqrt(sum2 / n), 0.02, 0.02 * 0.03);
  EXPECT_NEAR(1.0 - static_cast<double>(n) / emitted_at_wall, 0.05, 0.006);
}

TEST(LidarTest, SameSeedSamePointsBitForBitOnAnyNumberOfThreads) {
  const physics::Scene room = Room(12.0, 0.3f);
  PrescribedSpinParams b;
  b.yaw_rate_rad_s = 9.3;
  b.p0_m = Eigen::Vector3d(1.0, 2.0, 0.5);
  auto run = [&](int threads, std::uint64_t seed) {
    LidarParams p;
    p.num_threads = threads;
    p.seed = seed;
    p.angular_noise_deg = 0.05;
    Rig rig(room, p, b);
    return rig.Frames(3);
  };
  const auto a = run(1, 7), b1 = run(1, 7), c = run(2, 7), d = run(1, 8);
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a[k].size(), b1[k].size());
    ASSERT_EQ(a[k].size(), c[k].size());
    EXPECT_EQ(std::memcmp(a[k].points.data(), b1[k].points.data(), a[k].points.size() * sizeof(LidarPoint)), 0);
    EXPECT_EQ(std::memcmp(a[k].points.data(), c[k].points.data(), a[k].points.size() * sizeof(LidarPoint)), 0);
    const bool differs = a[k].size() != d[k].size() ||
                         std::memcmp(a[k].points.data(), d[k].points.data(), a[k].points.size() * sizeof(LidarPoint)) != 0;
    EXPECT_TRUE(differs);
  }
}

TEST(LidarTest, BadParametersAreNamed) {
  const physics::Scene room = Room(5.0);
  LidarParams p;
  p.pose_sample_rate_hz = 155.0;
  EXPECT_MESSAGE(Lidar(room, p), "pose_sample_rate_hz", "multiple of frame_rate_hz");
  p = LidarParams{};
  p.points_per_second = 123456.7;
  EXPECT_MESSAGE(Lidar(room, p), "points_per_second", "whole number");
  p = LidarParams{};
  p.elevation_min_deg = 60.0;
  EXPECT_MESSAGE(Lidar(room, p), "elevation_min_deg");
  p = LidarParams{};
  p.dropout_probability = 2.0;
  EXPECT_MESSAGE(Lidar(room, p), "dropout_probability");
  physics::Scene open;
  EXPECT_MESSAGE(Lidar(open, LidarParams{}), "not committed");
}

}  // namespace
}  // namespace spinner::systems
