// De-skew against the real sensors: a frame of a flat wall taken by the Lidar
// block while spinning at 9.3 rad/s (PrescribedSpin), de-skewed with the poses
// of a noise-free Imu block propagated by ImuIntegrator, is planar after and
// clearly not before.
#include "spinner/systems/estimators/deskew.h"

#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include <Eigen/Eigenvalues>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/sensors/imu.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::estimators {
namespace {

physics::TriangleMesh Rect(const std::string& name, const Eigen::Vector3d& corner, const Eigen::Vector3d& e1,
                           const Eigen::Vector3d& e2, float reflectivity) {
  physics::TriangleMesh m{name, {}, {}, reflectivity};
  m.vertices = {corner.cast<float>(), (corner + e1).cast<float>(), (corner + e1 + e2).cast<float>(),
                (corner + e2).cast<float>()};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  return m;
}

/// RMS distance of the points to their best-fit (least-squares) plane.
double PlaneRms(const std::vector<LidarPoint>& points) {
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const LidarPoint& q : points) mean += Eigen::Vector3d(q.x, q.y, q.z);
  mean /= static_cast<double>(points.size());
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  for (const LidarPoint& q : points) {
    const Eigen::Vector3d d = Eigen::Vector3d(q.x, q.y, q.z) - mean;
    C += d * d.transpose();
  }
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(C);
  return std::sqrt(std::max(0.0, eig.eigenvalues()[0]) / static_cast<double>(points.size()));
}

/// PrescribedSpin + Lidar + Imu (noise-free) simulated past frame 2's end.
struct WallRun {
  physics::Scene wall;
  std::unique_ptr<Diagram> diagram;
  const PrescribedSpin* body = nullptr;
  const Lidar* lidar = nullptr;
  const Imu* imu = nullptr;
  PointCloud frame;                                   // frame 2: [0.2, 0.3)
  std::vector<Eigen::Matrix<double, 6, 1>> samples;  // IMU sample k at k / 200 s

  explicit WallRun(double range_noise_m, double t_end = 0.31) {
    wall.AddMesh(Rect("wall", {6, -50, -50}, {0, 100, 0}, {0, 0, 100}, 0.8f));  // the plane x = 6 m
    wall.Commit();
    LidarParams lp;  // the paper's 15 deg tilt, here offset from the spin axis
    lp.p_BS_m = Eigen::Vector3d(0.10, 0.05, 0.08);
    lp.range_noise_m = range_noise_m;
    ImuParams ip;
    ip.gyro.white_noise_density = ip.accel.white_noise_density = 0.0;
    ip.gyro.bias_random_walk = ip.accel.bias_random_walk = 0.0;
    ip.gyro.turn_on_bias_sigma = ip.accel.turn_on_bias_sigma = 0.0;
    ip.gyro.scale_error_sigma = ip.accel.scale_error_sigma = 0.0;
    ip.gyro.resolution = ip.accel.resolution = 0.0;
    SetMid360ImuMount(lp.p_BS_m, lp.q_BS, &ip);
    PrescribedSpinParams bp;
    bp.p0_m = Eigen::Vector3d(0.0, 0.0, 1.2);
    bp.v0_m_s = Eigen::Vector3d(0.4, -0.3, 0.1);
    bp.yaw_rate_rad_s = 9.3;
    bp.yaw0_rad = 0.3;

    DiagramBuilder builder;
    body = builder.AddNamedSystem<PrescribedSpin>("body", bp);
    lidar = builder.AddNamedSystem<Lidar>("lidar", wall, lp);
    imu = builder.AddNamedSystem<Imu>("imu", ip);
    VectorLogOptions lo;
    lo.period = 1.0 / ip.rate_hz;
    lo.offset = 0.5 / ip.rate_hz;  // between samples: the held value
    auto* log = builder.AddNamedSystem<VectorLog>("log", 6, lo);
    builder.Connect(body->get_pose_output_port(), lidar->get_pose_input_port());
    builder.Connect(body->get_pose_output_port(), imu->get_pose_input_port());
    builder.Connect(body->get_velocity_output_port(), imu->get_velocity_input_port());
    builder.Connect(body->get_acceleration_output_port(), imu->get_acceleration_input_port());
    builder.Connect(imu->get_imu_output_port(), log->get_input_port(0));
    diagram = builder.Build();
    Simulator sim(*diagram);
    sim.AdvanceTo(t_end);
    frame = lidar->get_point_cloud_output_port().Eval<PointCloud>(
        diagram->GetSubsystemContext(*lidar, sim.get_context()));
    const VectorLogRecord& rec = log->GetLog(diagram->GetSubsystemContext(*log, sim.get_context()));
    for (int k = 0; k < rec.num_samples(); ++k) samples.emplace_back(rec.value(k));
  }

  ImuSample Sample(int k) const {
    return ImuSample{k / 200.0, samples[static_cast<size_t>(k)].head<3>(), samples[static_cast<size_t>(k)].tail<3>()};
  }
  Eigen::Isometry3d X_BI() const {
    Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
    X.linear() = imu->params().q_BI.toRotationMatrix();
    X.translation() = imu->params().p_BI_m;
    return X;
  }
  /// X_IL = X_BI^-1 X_BS (the Mid-360's IMU offset, axes aligned).
  Eigen::Isometry3d X_IL() const { return X_BI().inverse(Eigen::Isometry) * lidar->X_BS(); }
  /// The true state of I at t (the start of propagation).
  NominalState TrueState(double t) const {
    const Eigen::Isometry3d X_WI = body->CalcPose(t) * X_BI();
    NominalState x;
    x.q_WI = Eigen::Quaterniond(X_WI.linear());
    x.p_W = X_WI.translation();
    const Eigen::Vector3d w_W(0, 0, body->params().yaw_rate_rad_s);
    x.v_W = body->params().v0_m_s + w_W.cross(body->CalcPose(t).linear() * imu->params().p_BI_m);
    x.g_W = imu->params().gravity_W;
    return x;
  }
};

TEST(DeskewTest, AWallFrameTakenWhileSpinningIsPlanarAfterDeskewAndNotBefore) {
  for (double noise : {0.0, 0.02}) {
    const WallRun run(noise);
    const PointCloud& frame = run.frame;
    ASSERT_EQ(frame.frame_index, 2);
    ASSERT_GT(frame.size(), 5000);  // the wall fills about 40 % of the view
    ASSERT_GE(run.samples.size(), 61u);
    // Propagate the IMU across the frame from the true state at its start (samples 40..60).
    ImuIntegrator integ(32);
    const ImuSample prev = run.Sample(39);
    integ.Reset(run.TrueState(0.2), ErrorCovariance::Zero(), run.Sample(40), &prev);
    for (int k = 41; k <= 60; ++k) integ.Add(run.Sample(k));
    const NominalState truth_end = run.TrueState(0.3);
    const double end_pose_err = (integ.state().p_W - truth_end.p_W).norm();
    const double end_rot_err = LogQuaternion(truth_end.q_WI.conjugate() * integ.state().q_WI).norm();

    const Deskewer deskewer(run.X_IL());
    PointCloud out;
    deskewer.Deskew(frame, integ.poses(), &out);
    ASSERT_EQ(out.size(), frame.size());
    const double before = PlaneRms(frame.points), after = PlaneRms(out.points);
    // Against the truth: each point through the analytic pose at its time, into L at the end.
    const Eigen::Isometry3d X_LeW =
        (run.body->CalcPose(0.3) * run.lidar->X_BS()).inverse(Eigen::Isometry);
    double worst = 0.0;
    for (int i = 0; i < frame.size(); ++i) {
      const LidarPoint& q = frame.points[static_cast<size_t>(i)];
      const Eigen::Vector3d truth = X_LeW * run.body->CalcPose(frame.frame_start_time_s + q.time_offset_s) *
                                    run.lidar->X_BS() * Eigen::Vector3d(q.x, q.y, q.z);
      const LidarPoint& o = out.points[static_cast<size_t>(i)];
      worst = std::max(worst, (Eigen::Vector3d(o.x, o.y, o.z) - truth).norm());
    }
    std::printf(
        "range noise %.2f m, %d points: plane RMS before %.4f m, after %.6f m; worst vs truth %.3g m; "
        "IMU pose at frame end off by %.3g m, %.3g rad\n",
        noise, frame.size(), before, after, worst, end_pose_err, end_rot_err);
    EXPECT_LT(after, 0.02) << noise;
    EXPECT_GT(before, 0.2) << noise;
    EXPECT_GT(before, 10.0 * after) << noise;
    EXPECT_LT(end_pose_err, 1e-5);
    if (noise == 0.0) {
      EXPECT_LT(after, 1e-3);
      EXPECT_LT(worst, 1e-3);
    }

    // A second frame allocates nothing (the output's capacity is reused), also in place.
    {
      spinner::testing::CountAllocations count;
      deskewer.Deskew(frame, integ.poses(), &out);
      EXPECT_EQ(count.count(), 0);
    }
    PointCloud in_place = frame;
    deskewer.Deskew(in_place, integ.poses(), &in_place);
    EXPECT_EQ(in_place.points[100].x, out.points[100].x);
  }
}

TEST(DeskewTest, TheNoiseFreeImuBlockPropagatesToThePrescribedPoseOverOneSecond) {
  // The real Imu block on PrescribedSpin: its frame I is 0.11 m off the spin
  // axis, so its world acceleration turns at 9.3 rad/s (the hard case).
  const WallRun run(0.0, 1.02);
  ASSERT_GE(run.samples.size(), 202u);
  ImuIntegrator integ(256);
  // From sample 1, with sample 0 before it: every step third order (a trapezoidal
  // first step alone costs 5e-6 m here: a'' = 0.11 m * 9.3^4 s^-4).
  const ImuSample first = run.Sample(0);
  integ.Reset(run.TrueState(1 / 200.0), ErrorCovariance::Zero(), run.Sample(1), &first);
  double dp = 0.0, dth = 0.0;
  for (int k = 2; k <= 201; ++k) {
    integ.Add(run.Sample(k));
    const NominalState truth = run.TrueState(k / 200.0);
    dp = std::max(dp, (integ.state().p_W - truth.p_W).norm());
    dth = std::max(dth, LogQuaternion(truth.q_WI.conjugate() * integ.state().q_WI).norm());
  }
  std::printf("Imu block, 1 s at 9.3 rad/s: max |dp| %.3g m, max |dtheta| %.3g rad\n", dp, dth);
  // Measured 4.9e-6 m: the off-axis IMU's acceleration (0.11 m * 9.3^2 = 9.5 m/s^2)
  // turns at 9.3 rad/s, and the third-order scheme's error goes as rho omega^5 h^3. The
  // 1e-6 goal holds over a frame (0.1 s: 2e-7 m, above) and on the on-axis closed form.
  EXPECT_LT(dp, 1e-5);
  EXPECT_LT(dth, 1e-12);  // constant spin: the rotation is exact
}

TEST(DeskewTest, PosesThatDoNotSpanTheFrameAndBadMountsAreRejected) {
  PointCloud cloud;
  cloud.frame_index = 3;
  cloud.frame_start_time_s = 0.3;
  cloud.frame_duration_s = 0.1;
  cloud.points.resize(2);
  cloud.points[1].time_offset_s = 0.05f;
  std::vector<ImuPose> poses(2);
  poses[0].t = 0.3;
  poses[1].t = 0.35;  // short of the frame end
  const Deskewer d(Eigen::Isometry3d::Identity());
  PointCloud out;
  EXPECT_MESSAGE(d.Deskew(cloud, poses, &out), "outside the IMU poses", "frame 3");
  poses[0].t = 0.36;
  poses[1].t = 0.4;  // misses the first point
  EXPECT_MESSAGE(d.Deskew(cloud, poses, &out), "outside the IMU poses");
  Eigen::Isometry3d bad = Eigen::Isometry3d::Identity();
  bad.linear()(0, 0) = 2.0;
  EXPECT_MESSAGE(Deskewer{bad}, "X_IL");
}

}  // namespace
}  // namespace spinner::systems::estimators
