// AddSimulatedVehicle's wiring of the sensor imperfections: the rotor speeds reach the IMUs
// that vibrate (and only those have the port), the Mid-360 and its IMU sit on the true mount
// while SetLioMounts tells the LIO the nominal one, and the self returns get the vehicle's
// arms and rotors.
#include "spinner/diagrams/spinner/simulated_vehicle.h"

#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/constant.h"

namespace spinner::diagrams {
namespace {

physics::Scene Floor() {
  physics::Scene scene;
  physics::TriangleMesh m{"floor", {}, {}, 0.8f};
  m.vertices = {{-50, -50, 0}, {50, -50, 0}, {50, 50, 0}, {-50, 50, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  scene.AddMesh(std::move(m));
  scene.Commit();
  return scene;
}

TEST(SimulatedVehicleTest, ByDefaultNoImuHasARotorSpeedInput) {
  const physics::Scene scene = Floor();
  SimulatedVehicleParams p;
  p.scene = &scene;
  systems::DiagramBuilder builder;
  const SimulatedVehicle v = AddSimulatedVehicle(&builder, p);
  EXPECT_FALSE(v.imu->has_rotor_speed_input_port());
  EXPECT_FALSE(v.lidar_imu->has_rotor_speed_input_port());
  EXPECT_TRUE(v.lidar->X_BS().isApprox(v.lidar->X_BS_nominal(), 0.0));
}

TEST(SimulatedVehicleTest, VibratingImusReadThePlantsRotorSpeeds) {
  const physics::Scene scene = Floor();
  SimulatedVehicleParams p;
  p.scene = &scene;
  p.imu.vibration.accel_m_s2 = 3.0;
  p.lidar_imu.vibration.gyro_rad_s = 0.05;
  p.imu.accel.white_noise_density = 0.0;  // the vibration alone on top of the turn-on bias
  systems::DiagramBuilder builder;
  const SimulatedVehicle v = AddSimulatedVehicle(&builder, p);
  ASSERT_TRUE(v.imu->has_rotor_speed_input_port());
  ASSERT_TRUE(v.lidar_imu->has_rotor_speed_input_port());
  auto* rpm = builder.AddNamedSystem<systems::Constant>("rpm_cmd", Eigen::VectorXd::Constant(3, 16300.0));
  builder.Connect(rpm->get_output_port(0), v.plant->get_rpm_cmd_input_port());
  auto diagram = builder.Build();  // every input has a source
  systems::Simulator sim(*diagram);
  systems::Context& root = sim.get_mutable_context();
  SetTrimmedSpinningHover(*v.plant, &diagram->GetMutableSubsystemContext(*v.plant, &root),
                          Eigen::Vector3d(0, 0, 1.5));
  sim.AdvanceTo(0.1);
  // The rotor speeds the IMU saw are the plant's: its speed state holds them.
  const Eigen::VectorXd& x = diagram->GetSubsystemContext(*v.imu, sim.get_context()).get_discrete_state(0);
  const Eigen::VectorXd& rotor_rpm =
      v.plant->get_rotor_rpm_output_port().Eval(diagram->GetSubsystemContext(*v.plant, sim.get_context()));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(x[17 + i], rotor_rpm[i], 0.02 * rotor_rpm[i]) << i;
  EXPECT_GT(rotor_rpm.minCoeff(), 10000.0);
}

TEST(SimulatedVehicleTest, TheMountErrorMovesTheMid360AndItsImuButNotWhatTheLioIsTold) {
  const physics::Scene scene = Floor();
  SimulatedVehicleParams p;
  p.scene = &scene;
  p.lidar.extrinsic_error_rad = Eigen::Vector3d(0.017453, 0.0, 0.0);
  p.lidar.extrinsic_error_m = Eigen::Vector3d(0.01, 0.0, 0.0);
  systems::DiagramBuilder builder;
  const SimulatedVehicle v = AddSimulatedVehicle(&builder, p);
  const Eigen::Isometry3d X_nominal = Eigen::Translation3d(p.lidar.p_BS_m) * p.lidar.q_BS;
  const Eigen::Isometry3d error =
      Eigen::Translation3d(0.01, 0.0, 0.0) * Eigen::AngleAxisd(0.017453, Eigen::Vector3d::UnitX());
  EXPECT_TRUE(v.lidar->X_BS().isApprox(X_nominal * error, 1e-12));
  // The IMU inside the housing: at the Mid-360's offset from the true sensor frame.
  const systems::ImuParams& imu = v.lidar_imu->params();
  EXPECT_LT((imu.p_BI_m - (X_nominal * error) * systems::Mid360ImuOffset()).norm(), 1e-12);
  EXPECT_LT(imu.q_BI.angularDistance(Eigen::Quaterniond((X_nominal * error).linear())), 1e-9);
  // The LIO is told the nominal mounts.
  systems::estimators::LidarInertialOdometryParams lio;
  SetLioMounts(p, &lio);
  EXPECT_LT((lio.p_BI_m - X_nominal * systems::Mid360ImuOffset()).norm(), 1e-12);
  EXPECT_LT(lio.q_BI.angularDistance(p.lidar.q_BS), 1e-12);
  EXPECT_NEAR(lio.q_BI.angularDistance(imu.q_BI), 0.017453, 1e-9);
}

TEST(SimulatedVehicleTest, SelfReturnsGetTheVehiclesArmsAndRotors) {
  const physics::Scene scene = Floor();
  SimulatedVehicleParams p;
  p.scene = &scene;
  p.lidar.self_returns.enabled = true;
  p.vehicle.rotor_radius_m = 0.06;
  systems::DiagramBuilder builder;
  const SimulatedVehicle v = AddSimulatedVehicle(&builder, p);
  const systems::LidarSelfReturnParams& s = v.lidar->params().self_returns;
  ASSERT_EQ(s.hubs_B_m.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(s.hubs_B_m[static_cast<size_t>(i)].head<2>(), p.vehicle.rotor_xy_m[static_cast<size_t>(i)]);
    EXPECT_EQ(s.hubs_B_m[static_cast<size_t>(i)].z(), p.vehicle.hub_height_m);
  }
  EXPECT_EQ(s.rotor_radius_m, 0.06);
}

}  // namespace
}  // namespace spinner::diagrams
