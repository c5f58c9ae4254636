// The de-spun Mid-360 (SimulatedVehicleParams::lidar_despun, FlightStackParams::lidar_despun,
// sensors.lidar.despun): the wiring and its checks, and a closed-loop hover in the garage on the
// stack's own LIO estimating the platform, the encoder turning that into the body's state.
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/diagrams/spinner/simulated_vehicle.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>

#include "examples/support/flight_config.h"
#include "examples/support/simulated_flight.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/planning/lemniscate.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::diagrams {
namespace {

using ::spinner::testing::MessageOf;

physics::Scene Floor() {
  physics::Scene scene;
  physics::TriangleMesh m{"floor", {}, {}, 0.8f};
  m.vertices = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  scene.AddMesh(std::move(m));
  scene.Commit();
  return scene;
}

study::Config LioConfig() {
  study::Config c = study::Config::FromDefaults(std::string(physics::DefaultSpinnerYaml()) +
                                                examples::FlightConfigYaml("lio", false));
  c.Set("sensors.lidar.despun", "true");
  // No timing in tests: a loaded machine must not turn a slow solve into a fallback.
  c.Set("controller.nmpc.max_solve_time_s", "1.0");
  return c;
}

TEST(DespunLidarTest, TheVehicleAndTheStackAgreeOnTheDespunLidarOrDoNotConnect) {
  const physics::Scene scene = Floor();
  const auto hover = std::make_shared<systems::planning::HoverTrajectory>(Eigen::Vector3d(0, 0, 1));
  const study::Config config = LioConfig();
  const physics::SpinnerParams plant = physics::LoadSpinnerParams(config.Sub("spinner"));
  const FlightStackParams despun = examples::LoadFlightStackParams(config, plant);
  ASSERT_TRUE(despun.lidar_despun);
  FlightStackParams on_body = despun;
  on_body.lidar_despun = false;
  for (const bool vehicle_despun : {false, true}) {
    for (const bool stack_despun : {false, true}) {
      SCOPED_TRACE(std::to_string(vehicle_despun) + " " + std::to_string(stack_despun));
      SimulatedVehicleParams p;
      p.scene = &scene;
      p.lidar_despun = vehicle_despun;
      systems::DiagramBuilder builder;
      const SimulatedVehicle v = AddSimulatedVehicle(&builder, p);
      EXPECT_EQ(v.lidar_platform != nullptr, vehicle_despun);
      const FlightStack stack = AddFlightStack(&builder, hover, stack_despun ? despun : on_body);
      EXPECT_EQ(stack.lidar_encoder != nullptr, stack_despun);
      EXPECT_EQ(stack.platform_to_body != nullptr, stack_despun);
      if (vehicle_despun == stack_despun) {
        ConnectFlightStack(&builder, v, stack);
        EXPECT_NO_THROW(builder.Build());  // every input has a source, no algebraic loop
      } else {
        EXPECT_NE(MessageOf([&] { ConnectFlightStack(&builder, v, stack); }).find("lidar_despun"),
                  std::string::npos);
      }
    }
  }
  // A de-spun LiDAR needs the LiDAR, excludes self returns, and the stack needs its LIO.
  SimulatedVehicleParams p;
  p.lidar_despun = true;
  systems::DiagramBuilder builder;
  EXPECT_NE(MessageOf([&] { AddSimulatedVehicle(&builder, p); }).find("scene"), std::string::npos);
  p.scene = &scene;
  p.lidar.self_returns.enabled = true;
  EXPECT_NE(MessageOf([&] { AddSimulatedVehicle(&builder, p); }).find("self_returns"), std::string::npos);
  FlightStackParams external = despun;
  external.estimator = FlightStackParams::Estimator::kExternal;
  EXPECT_NE(MessageOf([&] { AddFlightStack(&builder, hover, external); }).find("kLio"), std::string::npos);
}

TEST(DespunLidarTest, TheConfigKeySetsBothFlagsAndNeedsTheLio) {
  study::Config c = LioConfig();
  diagrams::SimulatedVehicleParams vehicle;
  examples::LoadSimulatedSensors(c, &vehicle);
  EXPECT_TRUE(vehicle.lidar_despun);
  EXPECT_TRUE(examples::LoadFlightStackParams(c, physics::DefaultSpinnerParams()).lidar_despun);
  c.Set("estimator", "state_sensor");
  EXPECT_NE(MessageOf([&] { examples::LoadFlightStackParams(c, physics::DefaultSpinnerParams()); })
                .find("sensors.lidar.despun"),
            std::string::npos);
  c = LioConfig();
  c.Set("sensors.lidar.self_returns", "true");
  EXPECT_NE(MessageOf([&] { examples::LoadSimulatedSensors(c, &vehicle); }).find("sensors.lidar.despun"),
            std::string::npos);
  // Off by default.
  const study::Config defaults = study::Config::FromDefaults(std::string(physics::DefaultSpinnerYaml()) +
                                                             examples::FlightConfigYaml("lio", false));
  diagrams::SimulatedVehicleParams plain;
  examples::LoadSimulatedSensors(defaults, &plain);
  EXPECT_FALSE(plain.lidar_despun);
  EXPECT_FALSE(examples::LoadFlightStackParams(defaults, physics::DefaultSpinnerParams()).lidar_despun);
}

// One flight in the garage (an aisle's middle) on the stack's own LIO, from the trimmed spinning
// hover at the trajectory's start, with the LiDAR de-spun or (for comparison) on the body.
struct LioFlight {
  double ate = 0, tracking_rms = 0, tracking_max = 0, spin = 0, frames = 0, failures = 0, wall_s = 0;
  double lidar_yaw_drift = 0;     ///< max |yaw of x_S in W - its start|, rad
  double lidar_yaw_rate = 0;      ///< max |w_WS . z_W|, rad/s
  double attitude_error = 0;      ///< max angle between the stack's estimate and the true q_WB (from 0.5 s)
  double yaw_rate_error = 0;      ///< max |w_B,z estimated - true| (from 0.5 s)
};

LioFlight FlyLio(std::shared_ptr<const systems::planning::Trajectory> trajectory, double duration_s, bool despun) {
  study::Config config = LioConfig();
  config.Set("sensors.lidar.despun", despun ? "true" : "false");
  const physics::Scene scene = examples::LoadLioScene(config);
  examples::FlightSetup setup;
  setup.flight.vehicle = physics::LoadSpinnerParams(config.Sub("spinner"));
  setup.flight.stack = examples::LoadFlightStackParams(config, setup.flight.vehicle);
  setup.flight.state = examples::LoadStateSensorParams(config);
  SimulatedVehicleParams sensors;
  examples::LoadSimulatedSensors(config, &sensors);
  setup.flight.imu = sensors.imu;
  setup.flight.lidar_imu = sensors.lidar_imu;
  setup.flight.lidar = sensors.lidar;
  setup.flight.lidar_despun = sensors.lidar_despun;
  setup.start_m = trajectory->Eval(0.0).position;
  setup.trajectory = trajectory;
  setup.scene = &scene;
  examples::SimulatedFlight flight(setup);
  const SimulatedVehicle& v = flight.vehicle();
  EXPECT_EQ(v.lidar_platform != nullptr, despun);
  EXPECT_EQ(flight.stack().platform_to_body != nullptr, despun);
  // The LIO starts at its frame's state at t = 0: with the platform, B's pose without the spin.
  const vehicle::BodyState x0 = vehicle::BodyState::FromVector(flight.stack().lio->params().initial_state);
  EXPECT_EQ(x0.p_W, setup.start_m);
  EXPECT_EQ(x0.w_B.z(), despun ? 0.0 : flight.trim_yaw_rate_rad_s());

  // The sensor's frame S in W: on the platform's pose, or on the body's.
  const auto R_WS = [&] {
    const Eigen::VectorXd& pose =
        despun ? v.lidar_platform->get_pose_output_port().Eval(flight.context_of(*v.lidar_platform))
               : v.plant->get_pose_output_port().Eval(flight.context_of(*v.plant));
    return (Eigen::Quaterniond(pose[3], pose[4], pose[5], pose[6]).normalized() * v.lidar->X_BS().linear()).eval();
  };
  const auto yaw_of_x = [](const Eigen::Matrix3d& R) { return std::atan2(R(1, 0), R(0, 0)); };
  const double yaw0 = yaw_of_x(R_WS());
  LioFlight f;
  double sum_spin = 0.0;
  int n = 0;
  flight.Record();
  for (double t = 0.05; t <= duration_s + 1e-9; t += 0.05) {
    flight.AdvanceTo(t);
    flight.Record();
    f.lidar_yaw_drift = std::max(f.lidar_yaw_drift, std::abs(std::remainder(yaw_of_x(R_WS()) - yaw0, 2.0 * M_PI)));
    const Eigen::VectorXd& velocity =
        despun ? v.lidar_platform->get_velocity_output_port().Eval(flight.context_of(*v.lidar_platform))
               : v.plant->get_velocity_output_port().Eval(flight.context_of(*v.plant));
    f.lidar_yaw_rate = std::max(f.lidar_yaw_rate, std::abs(velocity[2]));
    // The stack's estimate is the body's (what the controllers read), not the platform's.
    const physics::SpinnerState x = flight.TrueState();
    const vehicle::BodyState est = vehicle::BodyState::FromVector(
        flight.stack().estimate->Eval(flight.context_of(flight.stack().estimate->get_system())));
    if (t >= 0.5) {
      f.attitude_error = std::max(f.attitude_error, est.q_WB.normalized().angularDistance(x.q_WB));
      f.yaw_rate_error = std::max(f.yaw_rate_error, std::abs(est.w_B.z() - x.w_B.z()));
    }
    sum_spin += x.w_B.z();
    ++n;
  }
  flight.Finish();
  const examples::WindowStats window = examples::CalcWindowStats(flight.trace(), 1.0);
  f.ate = flight.trace().EstimationRms();
  f.tracking_rms = window.rms;
  f.tracking_max = window.max;
  f.spin = sum_spin / n;
  f.frames = flight.SummarizeLio("").frames;
  f.failures = flight.nmpc_failures();
  f.wall_s = flight.wall_s();
  std::printf("%s LiDAR, %.0f s: ATE %.4f m, tracking from 1 s rms %.4f max %.4f m, spin %.2f rad/s, LiDAR yaw "
              "drift %.3f deg, |yaw rate| max %.4f rad/s, estimate's attitude error max %.3f deg, yaw rate error "
              "max %.4f rad/s, frames %.0f, NMPC failures %.0f, wall %.1f s\n",
              despun ? "de-spun" : "spinning", duration_s, f.ate, f.tracking_rms, f.tracking_max, f.spin,
              f.lidar_yaw_drift * 180.0 / M_PI, f.lidar_yaw_rate, f.attitude_error * 180.0 / M_PI, f.yaw_rate_error,
              f.frames, f.failures, f.wall_s);
  return f;
}

TEST(DespunLidarTest, HoversOnTheLioWhileTheLidarsYawStaysFixed) {
  const auto hover = std::make_shared<systems::planning::HoverTrajectory>(Eigen::Vector3d(0.0, 0.0, 1.2));
  const LioFlight f = FlyLio(hover, 6.0, true);
  EXPECT_GT(f.spin, 5.0);  // the body spins (its trim rate, 9.3 rad/s for the 30 mm plates)
  EXPECT_GT(f.frames, 50.0);
  EXPECT_EQ(f.failures, 0.0);
  // Bounds about twice the measured figures (deterministic: seeded sensors, no solve near its
  // limit): ATE 0.0030 m; tracking from 1 s RMS 0.0060 m, max 0.012 m; the LiDAR's world yaw
  // within 0.38 deg of its start and its rate about z_W at most 0.0048 rad/s while the body
  // spins at 9.26 rad/s; the estimate's attitude (the body's, through the encoder) within
  // 0.082 deg of the truth, its yaw rate within 0.0024 rad/s (TheSameHoverWithTheLidarSpinning
  // below for the other arm).
  EXPECT_LT(f.ate, 0.006);
  EXPECT_LT(f.tracking_rms, 0.012);
  EXPECT_LT(f.tracking_max, 0.025);
  EXPECT_LT(f.lidar_yaw_drift, 0.8 * M_PI / 180.0);
  EXPECT_LT(f.lidar_yaw_rate, 0.01);
  EXPECT_LT(f.attitude_error, 0.17 * M_PI / 180.0);
  EXPECT_LT(f.yaw_rate_error, 0.005);
}

TEST(DespunLidarTest, FliesALemniscateSegmentOnTheLio) {
  const auto lemniscate = std::make_shared<systems::planning::Lemniscate>(systems::planning::LemniscateParams{});
  const LioFlight f = FlyLio(lemniscate, 8.0, true);
  EXPECT_EQ(f.failures, 0.0);
  // Bounds about twice the measured figures: ATE 0.0055 m; tracking from 1 s RMS 0.0089 m, max
  // 0.0123 m; the LiDAR's world yaw within 3.5 deg of its start (the platform follows z_B's
  // tilts in the turns without its spin, and a tilt that goes round turns it: the cone's solid
  // angle, despun_platform_test.cc), its rate about z_W at most 0.028 rad/s; the estimate's
  // attitude within 0.145 deg. With the LiDAR spinning the same segment flies ATE 0.0134 m,
  // tracking RMS 0.0168 m.
  EXPECT_LT(f.ate, 0.011);
  EXPECT_LT(f.tracking_rms, 0.018);
  EXPECT_LT(f.tracking_max, 0.025);
  EXPECT_LT(f.lidar_yaw_drift, 7.0 * M_PI / 180.0);
  EXPECT_LT(f.lidar_yaw_rate, 0.056);
  EXPECT_LT(f.attitude_error, 0.3 * M_PI / 180.0);
}

// The campaign's other arm: the same hover with the LiDAR on the body, for the contrast.
TEST(DespunLidarTest, TheSameHoverWithTheLidarSpinning) {
  const auto hover = std::make_shared<systems::planning::HoverTrajectory>(Eigen::Vector3d(0.0, 0.0, 1.2));
  const LioFlight f = FlyLio(hover, 6.0, false);
  EXPECT_EQ(f.failures, 0.0);
  // Measured: ATE 0.0097 m, tracking RMS 0.0138 m, max 0.0268 m; the sensor turns with the body
  // (9.30 rad/s at most about z_W). The estimate's attitude is off by up to 2.64 deg: the LIO's
  // held output between its 200 Hz updates, at 9.3 rad/s (lidar_inertial_odometry.h); de-spun,
  // the body's yaw comes from the encoder, read when the estimate is.
  EXPECT_LT(f.ate, 0.02);
  EXPECT_LT(f.tracking_rms, 0.028);
  EXPECT_NEAR(f.lidar_yaw_rate, f.spin, 0.5);
  EXPECT_LT(f.attitude_error, 5.3 * M_PI / 180.0);
}

}  // namespace
}  // namespace spinner::diagrams
