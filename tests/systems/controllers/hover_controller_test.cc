#include "spinner/systems/controllers/hover_controller.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include <Eigen/LU>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;

using ::spinner::testing::MessageOf;

VectorXd State(const Vector3d& p, const Quaterniond& q, const Vector3d& v, const Vector3d& w) {
  vehicle::BodyState s;
  s.p_W = p;
  s.q_WB = q;
  s.v_W = v;
  s.w_B = w;
  return s.ToVector();
}

TEST(HoverControllerTest, AtTheSetPointItCommandsTheHoverSpeedsOfEq5) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const HoverController controller(physics::MakeVehicleModel(vehicle));
  auto context = controller.CreateDefaultContext();
  controller.get_state_input_port().FixValue(
      context.get(), State(Vector3d(0, 0, 1), Quaterniond::Identity(), Vector3d::Zero(),
                           Vector3d(0, 0, 9.3)));
  controller.get_position_ref_input_port().FixValue(context.get(), Vector3d(0, 0, 1));
  const VectorXd rpm = controller.get_rpm_cmd_output_port().Eval(*context);
  // Spinning about z_B alone: no tilt error, no roll/pitch rate, w x J w has no x, y part.
  EXPECT_LT((rpm - vehicle.CalcHoverRpm()).norm(), 1e-6);
  EXPECT_TRUE(controller.HasDirectFeedthrough(0, 0));
  EXPECT_EQ(controller.num_continuous_states(), 1);
}

TEST(HoverControllerTest, AllocationDropsTheYawRowAndTiltsTowardsTheError) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const HoverController controller(physics::MakeVehicleModel(vehicle));
  auto context = controller.CreateDefaultContext();
  // The set point is ahead (+x) of a yawed vehicle: it must tilt its thrust towards +x_W.
  const Quaterniond q(Eigen::AngleAxisd(0.7, Vector3d::UnitZ()));
  controller.get_state_input_port().FixValue(
      context.get(), State(Vector3d(0, 0, 1), q, Vector3d::Zero(), Vector3d::Zero()));
  controller.get_position_ref_input_port().FixValue(context.get(), Vector3d(0.3, 0, 1));
  const HoverController::Command c = controller.CalcCommand(*context);
  // The angular acceleration it asks for, in W, turns z_b towards +x_W: about +y_W.
  const Vector3d alpha_W = q * vehicle.inertia_kg_m2.cwiseInverse().cwiseProduct(c.torque_n_m);
  EXPECT_GT(alpha_W.y(), 0.0);
  EXPECT_NEAR(alpha_W.x(), 0.0, 1e-9 * alpha_W.norm());
  // u solves rows 1-3 of Eq. 5 exactly (the rotors' forces u_i z_B at the hubs and their
  // moments r_i x F_i); the yaw row then follows.
  double T = 0.0;
  Vector3d tau = Vector3d::Zero();
  for (int i = 0; i < 3; ++i) {
    const Vector3d r(vehicle.rotor_xy_m[static_cast<size_t>(i)].x(),
                     vehicle.rotor_xy_m[static_cast<size_t>(i)].y(), 0.0);
    T += c.rotor_thrust_n[i];
    tau += r.cross(c.rotor_thrust_n[i] * Vector3d::UnitZ());
  }
  EXPECT_NEAR(T, c.thrust_n, 1e-9);
  EXPECT_NEAR(tau.x(), c.torque_n_m.x(), 1e-9);
  EXPECT_NEAR(tau.y(), c.torque_n_m.y(), 1e-9);
  EXPECT_NEAR(controller.model().CalcFullAllocationMatrix().row(3).dot(c.rotor_thrust_n),
              vehicle.torque_coeff_m * (-c.rotor_thrust_n[0] + c.rotor_thrust_n[1] + c.rotor_thrust_n[2]),
              1e-12);
}

TEST(HoverControllerTest, TakesOffHoversAtOneMetreAndLetsTheVehicleSpin) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  DiagramBuilder builder;
  auto* plant = builder.AddNamedSystem<physics::SpinnerPlant>("plant", vehicle);
  auto* controller = builder.AddNamedSystem<HoverController>("controller", physics::MakeVehicleModel(vehicle));
  auto* ref = builder.AddNamedSystem<Constant>("ref", Vector3d(0.0, 0.0, 1.0));
  auto* still = builder.AddNamedSystem<Constant>("still_air", Vector3d::Zero());
  VectorLogOptions log_options;
  log_options.period = 0.05;
  auto* log = builder.AddNamedSystem<VectorLog>("log", 13, log_options);
  builder.Connect(plant->get_state_output_port(), controller->get_state_input_port());
  builder.Connect(ref->get_output_port(0), controller->get_position_ref_input_port());
  builder.Connect(controller->get_rpm_cmd_output_port(), plant->get_rpm_cmd_input_port());
  builder.Connect(still->get_output_port(0), plant->get_wind_input_port());
  builder.Connect(plant->get_state_output_port(), log->get_input_port(0));
  auto diagram = builder.Build();

  Simulator sim(*diagram);
  auto& plant_context = diagram->GetMutableSubsystemContext(*plant, &sim.get_mutable_context());
  plant->SetRestingOnGround(&plant_context, 0.0, 0.0, 0.0);
  IntegratorConfig config;
  config.variable.rtol = 1e-6;
  sim.set_integrator(MakeIntegrator("arkode-dp", config));
  sim.AdvanceTo(20.0);

  const physics::SpinnerState s = plant->GetSpinnerState(plant_context);
  EXPECT_NEAR(s.p_W.z(), 1.0, 0.01);
  EXPECT_LT(s.p_W.head<2>().norm(), 0.05);
  EXPECT_LT(s.v_W.norm(), 0.05);
  const double tilt = std::acos(std::clamp((s.q_WB * Vector3d::UnitZ()).z(), -1.0, 1.0));
  EXPECT_LT(tilt, 0.02);
  // Spinning at the plant's own quasi-static rate (positive: Eq. 1's sense).
  const double steady = plant->CalcSteadyYawRate();
  EXPECT_GT(s.w_B.z(), 1.0);
  EXPECT_NEAR(s.w_B.z(), steady, 0.02 * steady);
  // The climb was orderly: no overshoot worth the name, never below the ground.
  const auto& record = log->GetLog(diagram->GetSubsystemContext(*log, sim.get_context()));
  double max_z = 0.0, max_tilt = 0.0;
  for (int k = 0; k < record.num_samples(); ++k) {
    const auto x = record.value(k);
    max_z = std::max(max_z, vehicle::BodyState::Position(x).z());
    const Quaterniond q = vehicle::BodyState::Attitude(x);
    if (record.time(k) > 1.0) {
      max_tilt = std::max(max_tilt, std::acos(std::clamp((q * Vector3d::UnitZ()).z(), -1.0, 1.0)));
    }
  }
  EXPECT_LT(max_z, 1.1);
  EXPECT_LT(max_tilt, 0.1);
}

TEST(HoverControllerTest, BadParametersAreRejectedNamingThem) {
  const vehicle::VehicleModel model = physics::MakeVehicleModel(physics::DefaultSpinnerParams());
  vehicle::VehicleModel bad = model;
  bad.mass_kg = -1.0;
  EXPECT_NE(MessageOf([&] { HoverController c(bad); }).find("VehicleModel: mass_kg"), std::string::npos);
  bad = model;
  bad.rotor_xy_m[2] = Eigen::Vector2d(0.25, 0.0);
  bad.rotor_xy_m[1] = Eigen::Vector2d(-0.125, 0.0);
  EXPECT_NE(MessageOf([&] { HoverController c(bad); }).find("rotor_xy_m"), std::string::npos);
  HoverControllerParams p;
  p.max_tilt_rad = 2.0;
  EXPECT_NE(MessageOf([&] { HoverController c(model, p); }).find("HoverControllerParams: max_tilt_rad"),
            std::string::npos);
  p = HoverControllerParams();
  p.attitude_damping = 0.0;
  EXPECT_NE(MessageOf([&] { HoverController c(model, p); }).find("attitude_damping"), std::string::npos);
}

}  // namespace
}  // namespace spinner::systems
