// LidarInertialOdometry against the truth of a prescribed motion: a body spinning at
// 9.3 rad/s while translating through a room with pillars, seen by the simulated Mid-360
// and its IMU with their default noise (turn-on biases, scale errors, range noise).
#include "spinner/systems/estimators/lidar_inertial_odometry.h"

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/mux.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/sensors/imu.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/lio_rig.h"
#include "tests/test_utilities/lio_room.h"

namespace spinner::systems::estimators {
namespace {

using spinner::testing::MakeRoom;

struct LioRun {
  physics::Scene room = MakeRoom();
  std::unique_ptr<Diagram> diagram;
  const PrescribedSpin* body = nullptr;
  const LidarInertialOdometry* lio = nullptr;
  const VectorLog* log = nullptr;
  std::unique_ptr<Simulator> sim;

  LioRun(const PrescribedSpinParams& bp, bool known_start, double t_end) {
    DiagramBuilder builder;
    const spinner::testing::LioRig rig = spinner::testing::AddLioRig(&builder, room, bp, known_start);
    body = rig.body;
    lio = rig.lio;
    VectorLogOptions lo;
    lo.period = 0.01;
    lo.offset = 0.0025;
    log = builder.AddNamedSystem<VectorLog>("log", 13 + kHealthSize, lo);
    auto* mux = builder.AddNamedSystem<Mux>("mux", std::vector<int>{13, kHealthSize});
    builder.Connect(lio->get_state_output_port(), mux->get_input_port(0));
    builder.Connect(lio->get_health_output_port(), mux->get_input_port(1));
    builder.Connect(mux->get_output_port(0), log->get_input_port(0));
    diagram = builder.Build();
    sim = std::make_unique<Simulator>(*diagram);
    sim->AdvanceTo(t_end);
  }
  const VectorLogRecord& record() const { return log->GetLog(diagram->GetSubsystemContext(*log, sim->get_context())); }
  const LioFilter& filter() const { return lio->filter(diagram->GetSubsystemContext(*lio, sim->get_context())); }
};

TEST(LidarInertialOdometryTest, TracksASpinningTranslatingBodyInARoomToCentimetres) {
  PrescribedSpinParams bp;
  bp.p0_m = Eigen::Vector3d(2.0, 2.0, 1.2);
  bp.v0_m_s = Eigen::Vector3d(0.5, 0.3, 0.05);
  bp.yaw_rate_rad_s = 9.3;
  bp.yaw0_rad = 0.4;
  const LioRun run(bp, /*known_start=*/true, 6.0);
  const VectorLogRecord& rec = run.record();
  ASSERT_GT(rec.num_samples(), 500);
  double sum2 = 0.0, max_err = 0.0, max_att = 0.0;
  int n = 0;
  for (int k = 0; k < rec.num_samples(); ++k) {
    const double t = rec.time(k);
    if (t < 0.2) continue;
    const Eigen::VectorXd y = rec.value(k);
    // The estimate is of the last IMU sample the LIO read (it updates 1 ms after each).
    const Eigen::Isometry3d X = run.body->CalcPose(std::floor((t - 0.001) / 0.005 + 1e-9) * 0.005);
    const double e = (y.head<3>() - X.translation()).norm();
    const Eigen::Quaterniond q_est(y[3], y[4], y[5], y[6]);
    const double att = Eigen::AngleAxisd(Eigen::Quaterniond(X.linear()).conjugate() * q_est).angle();
    sum2 += e * e;
    max_err = std::max(max_err, e);
    max_att = std::max(max_att, att);
    ++n;
  }
  const double rmse = std::sqrt(sum2 / n);
  const Eigen::VectorXd last = rec.value(rec.num_samples() - 1);
  std::printf("LIO in a room, 6 s at 9.3 rad/s: ATE %.4f m, max %.4f m, max attitude %.3f deg, matched %g/%g, "
              "%g it, %.2f ms, map %g points\n",
              rmse, max_err, max_att * 180 / M_PI, last[13 + kHealthPointsMatched],
              last[13 + kHealthPointsDownsampled], last[13 + kHealthIterations], last[13 + kHealthWallMs],
              last[13 + kHealthMapPoints]);
  EXPECT_LT(rmse, 0.03);
  EXPECT_LT(max_err, 0.08);
  EXPECT_LT(max_att, 1.0 * M_PI / 180.0);
  EXPECT_GE(last[13 + kHealthFrames], 58);
  EXPECT_EQ(last[13 + kHealthSkippedFrames], 0);
  EXPECT_GT(last[13 + kHealthPointsMatched], 300);
  EXPECT_EQ(last[13 + kHealthUpdated], 1.0);
  // The gyro bias estimate approaches the turn-on bias the IMU drew (scale errors make the
  // effective bias differ along the spin axis, so only its magnitude is bounded here).
  EXPECT_LT(run.filter().state().b_g.norm(), 0.05);
  // filter() is the filter the simulation ran.
  EXPECT_EQ(static_cast<double>(run.filter().frames_processed()), last[13 + kHealthFrames]);
  EXPECT_GT(run.filter().map().size(), 10000u);
}

// The registered frame: every return of the last processed frame, de-skewed and placed in W by
// the estimate, lies on the room's geometry (to the range noise and the estimate's error), from
// the LiDAR's true origin at the frame's update time; it is made once per frame and shared.
TEST(LidarInertialOdometryTest, TheRegisteredFrameLiesOnTheSceneFromTheSensorsOrigin) {
  PrescribedSpinParams bp;
  bp.p0_m = Eigen::Vector3d(2.0, 2.0, 1.2);
  bp.v0_m_s = Eigen::Vector3d(0.5, 0.3, 0.05);
  bp.yaw_rate_rad_s = 9.3;
  bp.yaw0_rad = 0.4;
  const LioRun run(bp, /*known_start=*/true, 3.0);
  const Context& c = run.diagram->GetSubsystemContext(*run.lio, run.sim->get_context());
  const auto& handle = run.lio->get_registered_frame_output_port().Eval<RegisteredFrameHandle>(c);
  ASSERT_TRUE(handle);
  const RegisteredFrame& f = *handle;
  EXPECT_EQ(f.frame_index, run.filter().last_mapped_frame_index());
  EXPECT_GE(f.frame_index, 27);
  EXPECT_EQ(f.points_W.size(), run.filter().last_deskewed().points.size());
  EXPECT_GT(f.points_W.size(), 15000u);  // all returns, not the downsampled ones
  // The origin: the true sensor position at t_u (the default mount, 8 cm above the CoM).
  const Eigen::Vector3d origin = run.body->CalcPose(f.time_s) * LidarParams{}.p_BS_m;
  EXPECT_LT((f.sensor_origin_W - origin).norm(), 0.05);
  // The points: on the room's walls, pillars or crate.
  int far = 0;
  double sum2 = 0.0;
  for (const Eigen::Vector3f& p : f.points_W) {
    const double d = spinner::testing::DistanceToRoom(p.cast<double>());
    sum2 += d * d;
    far += d > 0.15;
  }
  // Range noise 2 cm (1 sigma) and the estimate's error: measured RMS 0.016 m and none farther
  // than 15 cm (frame 28); bounds about twice the RMS, and 0.5 % of the points.
  const double rms = std::sqrt(sum2 / static_cast<double>(f.points_W.size()));
  EXPECT_LT(rms, 0.035);
  EXPECT_LT(far, static_cast<int>(f.points_W.size() / 200));
  // Read again: the same frame, not a copy.
  EXPECT_EQ(run.lio->get_registered_frame_output_port().Eval<RegisteredFrameHandle>(c).get(), handle.get());
  std::printf("registered frame %lld: %zu points, RMS %.4f m from the room, %d beyond 15 cm\n",
              static_cast<long long>(f.frame_index), f.points_W.size(), rms, far);
}

TEST(LidarInertialOdometryTest, InitializesFromRestWithGravityAndGyroBias) {
  PrescribedSpinParams bp;  // at rest
  bp.p0_m = Eigen::Vector3d(5.0, 5.0, 1.0);
  bp.yaw0_rad = 0.0;
  const LioRun run(bp, /*known_start=*/false, 2.0);
  const LioFilter& f = run.filter();
  ASSERT_TRUE(f.initialized());
  // Level within the accelerometers' turn-on bias (7 mg: 0.4 deg) and the tilt it causes.
  const Eigen::Isometry3d X = run.body->CalcPose(2.0);
  const Eigen::VectorXd y = run.record().value(run.record().num_samples() - 1);
  const Eigen::Quaterniond q_est(y[3], y[4], y[5], y[6]);
  const Eigen::Vector3d z_est = q_est * Eigen::Vector3d::UnitZ();
  EXPECT_LT(std::acos(std::min(1.0, z_est.z())), 1.0 * M_PI / 180.0);
  EXPECT_LT((y.head<3>() - X.translation()).norm(), 0.03);
  EXPECT_GE(y[13 + kHealthFrames], 10);
}

TEST(LidarInertialOdometryTest, RejectsBadParametersByName) {
  LidarInertialOdometryParams p;
  p.update_rate_hz = 0.0;
  EXPECT_MESSAGE(LidarInertialOdometry{p}, "update_rate_hz");
  p = {};
  p.initial_state = Eigen::VectorXd::Zero(12);
  EXPECT_MESSAGE(LidarInertialOdometry{p}, "initial_state");
  p = {};
  p.filter.point_sigma_m = -1.0;
  EXPECT_MESSAGE(LidarInertialOdometry{p}, "point_sigma_m");
  p = {};
  p.filter.scan_leaf_m = 0.0;
  EXPECT_MESSAGE(LidarInertialOdometry{p}, "scan_leaf_m");
}

TEST(LioFilterTest, NonFiniteImuSamplesAreRejectedByField) {
  LioFilter f;
  ImuSample s;
  s.t = 0.0;
  s.gyro.x() = std::nan("");
  EXPECT_MESSAGE(f.AddImu(s), "gyro");
  s.gyro.setZero();
  s.accel.z() = INFINITY;
  EXPECT_MESSAGE(f.AddImu(s), "accel");
}

}  // namespace
}  // namespace spinner::systems::estimators
