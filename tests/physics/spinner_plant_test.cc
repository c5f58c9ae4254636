#include "spinner/physics/spinner_plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <string>

#include <Eigen/Geometry>
#include <Eigen/LU>

#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/study/config.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::physics {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;
using systems::Context;
using S = vehicle::BodyState;

constexpr double kRpm = 2.0 * M_PI / 60.0;

using ::spinner::testing::MessageOf;

/// The paper's model: every extra switched off.
SpinnerParams PaperModel() {
  SpinnerParams p = DefaultSpinnerParams();
  p.rotor_drag = false;
  p.inflow_correction = false;
  p.plates_enabled = false;
  p.ground_enabled = false;
  p.rotor_gyroscopics = false;
  return p;
}

std::unique_ptr<Context> HoverContext(const SpinnerPlant& plant, const Vector3d& rpm,
                                      double yaw_rate = 0.0) {
  auto context = plant.CreateDefaultContext();
  SpinnerState s;
  s.p_W = Vector3d(0.0, 0.0, 5.0);
  s.w_B = Vector3d(0.0, 0.0, yaw_rate);
  s.rotor_rpm = rpm;
  plant.SetSpinnerState(context.get(), s);
  plant.get_rpm_cmd_input_port().FixValue(context.get(), rpm);
  plant.get_wind_input_port().FixValue(context.get(), Vector3d::Zero());
  return context;
}

// --- Hover trim -----------------------------------------------------------------------

TEST(SpinnerPlantTest, HoverTrimBalancesWeightAndTiltWithTheYawTorqueOfEq1) {
  SpinnerParams p = DefaultSpinnerParams();
  p.plates_enabled = false;
  const SpinnerPlant plant(p);
  const Vector3d rpm = p.CalcHoverRpm();
  EXPECT_NEAR(rpm.mean(), 16300.0, 200.0);  // sqrt(m g / (3 k_t)) = 16,331 rpm
  auto context = HoverContext(plant, rpm);
  const Eigen::Matrix<double, 6, 1> a = plant.CalcBodyAcceleration(*context, 0);
  EXPECT_NEAR(a[5], 0.0, 1e-9);  // vertical
  EXPECT_NEAR(a[0], 0.0, 1e-9);  // roll
  EXPECT_NEAR(a[1], 0.0, 1e-9);  // pitch
  const SpinnerLoads loads = plant.CalcLoads(*context);
  const Vector3d u = loads.thrust_n;
  const double tau_z = loads.Total().torque.z();
  EXPECT_NEAR(tau_z, p.torque_coeff_m * (-u[0] + u[1] + u[2]), 1e-12);
  // k_y m g / 3 = 0.0564 N m; with rotor 0 slightly further out than 1 and 2
  // (0.125 vs 0.126 / 2 lever arms), u0 = 1.008 u1 and the exact value is 0.0558.
  const double k_y_mg_3 = p.torque_coeff_m * p.mass_kg * p.gravity_m_s2 / 3.0;
  EXPECT_NEAR(k_y_mg_3, 0.0564, 5e-5);
  EXPECT_NEAR(tau_z, k_y_mg_3, 0.015 * k_y_mg_3);
  // The yaw acceleration is that torque over J_zz (the total, rotors included).
  EXPECT_NEAR(a[2] * p.inertia_kg_m2.z(), tau_z, 1e-9);
  // An accelerometer in hover reads +g along z_B.
  const VectorXd f = plant.get_specific_force_output_port().Eval(*context);
  EXPECT_LT((f - Vector3d(0, 0, p.gravity_m_s2)).norm(), 1e-9);
}

TEST(SpinnerPlantTest, PlatesRecoverPartOfTheYawTorqueInHover) {
  const SpinnerParams p = DefaultSpinnerParams();
  const SpinnerPlant plant(p);
  auto context = HoverContext(plant, p.CalcHoverRpm());
  const SpinnerLoads loads = plant.CalcLoads(*context);
  // No crossflow: each plate returns rho C_D S w (k_s v_i)^2 / 8 against its rotor's torque.
  double expected = 0.0;
  for (int i = 0; i < 3; ++i) {
    expected += p.spin[i] * plant.plate().CalcHoverRecovery(loads.induced_velocity_m_s[i]);
  }
  EXPECT_NEAR(loads.plates.torque.z(), expected, 1e-12);
  EXPECT_LT(loads.plates.force.norm(), 1e-12);
  EXPECT_LT(loads.plates.torque.z() * loads.rotor_torque.torque.z(), 0.0);  // opposes
}

TEST(SpinnerPlantTest, HoverTrimAtASpinIncludesTheExtras) {
  const SpinnerParams p = DefaultSpinnerParams();
  const SpinnerPlant plant(p);
  const Vector3d rpm = plant.CalcHoverTrimRpm(9.3);
  auto context = HoverContext(plant, rpm, 9.3);
  const Eigen::Matrix<double, 6, 1> a = plant.CalcBodyAcceleration(*context, 0);
  EXPECT_NEAR(a[5], 0.0, 1e-8);
  EXPECT_NEAR(a[0], 0.0, 1e-8);
  EXPECT_NEAR(a[1], 0.0, 1e-8);
  // The in-plane flow of the spin raises thrust a little (inflow correction),
  // so the trim needs slightly less than the paper's hover speed.
  const SpinnerLoads loads = plant.CalcLoads(*context);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(loads.thrust_factor[i], 1.0);
    EXPECT_LT(loads.thrust_factor[i], 1.02);
    EXPECT_LT(rpm[i], p.CalcHoverRpm()[i]);
  }
  // Spinning, the H-forces and the plates damp the spin.
  EXPECT_LT(loads.rotor_drag.torque.z(), 0.0);
  const double steady = plant.CalcSteadyYawRate();
  EXPECT_GT(steady, 1.0);
  EXPECT_LT(steady, 60.0);
}

// --- Against an independent implementation of Eqs. 2-6 ---------------------------------

/// x = [the body state (13, vehicle::BodyState); rpm (3)]; Eqs. 2-6 with first-order motors.
struct PaperEquations {
  static constexpr int kRpm = S::kSize;
  double m = 1.15, g = 9.81, k_t = 1.41e-8, k_y = 0.015, tau = 0.03;
  Matrix3d J = Vector3d(5.59e-3, 5.77e-3, 6.05e-3).asDiagonal();
  Matrix3d D = Vector3d(0.48, 0.50, 0.65).asDiagonal();
  Eigen::Matrix<double, 4, 3> M;  // Eq. 5, Table II
  Vector3d rpm_cmd;
  PaperEquations() {
    const double rx1 = 0.108, rx2 = 0.108, ry0 = 0.125, ry1 = 0.063, ry2 = 0.063;
    M << 1, 1, 1, 0, rx1, -rx2, -ry0, ry1, ry2, -k_y, k_y, k_y;
  }
  Eigen::Matrix<double, 16, 1> f(const Eigen::Matrix<double, 16, 1>& x) const {
    const Quaterniond q = S::Attitude(x);
    const Matrix3d R = q.normalized().toRotationMatrix();
    const Vector3d v = S::Velocity(x), w = S::AngularVelocity(x), rpm = x.segment<3>(kRpm);
    const Vector3d u = k_t * rpm.cwiseProduct(rpm);
    const Eigen::Vector4d Tt = M * u;  // [T; tau]
    Eigen::Matrix<double, 16, 1> d;
    S::Position(d) = v;
    const Quaterniond qd = q * Quaterniond(0.0, w.x(), w.y(), w.z());
    S::QuaternionCoeffs(d) = 0.5 * Eigen::Vector4d(qd.w(), qd.x(), qd.y(), qd.z());
    S::Velocity(d) = (Tt[0] * R.col(2) - R * D * R.transpose() * v) / m + Vector3d(0, 0, -g);
    S::AngularVelocity(d) = J.inverse() * (Tt.tail<3>() - w.cross(J * w));
    d.segment<3>(kRpm) = (rpm_cmd - rpm) / tau;
    return d;
  }
};

TEST(SpinnerPlantTest, MatchesThePaperEquationsWithTheExtrasOff) {
  const SpinnerParams p = PaperModel();
  const SpinnerPlant plant(p);
  const Vector3d rpm0 = p.CalcHoverRpm() + Vector3d(150.0, -100.0, 60.0);
  const Vector3d rpm_cmd = p.CalcHoverRpm() + Vector3d(-120.0, 180.0, -40.0);
  const Vector3d p0(0.3, -0.2, 1.0), v0(0.4, -0.3, 0.2), w0(0.2, -0.3, 4.0);
  const Quaterniond q0(Eigen::AngleAxisd(0.3, Vector3d(1, -2, 0.5).normalized()));

  // Reference: RK4, h = 1e-4.
  PaperEquations eq;
  eq.rpm_cmd = rpm_cmd;
  Eigen::Matrix<double, 16, 1> x;
  S::Position(x) = p0;
  S::SetAttitude(x, q0);
  S::Velocity(x) = v0;
  S::AngularVelocity(x) = w0;
  x.segment<3>(PaperEquations::kRpm) = rpm0;
  const double h = 1e-4, t_end = 2.0;
  for (int k = 0; k < static_cast<int>(std::lround(t_end / h)); ++k) {
    const auto k1 = eq.f(x), k2 = eq.f(x + 0.5 * h * k1), k3 = eq.f(x + 0.5 * h * k2),
               k4 = eq.f(x + h * k3);
    x += h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
    S::QuaternionCoeffs(x).normalize();
  }

  // The plant, through the Simulator with a tight variable-step method.
  auto context = plant.CreateDefaultContext();
  SpinnerState s;
  s.p_W = p0;
  s.q_WB = q0;
  s.v_W = v0;
  s.w_B = w0;
  s.rotor_rpm = rpm0;
  plant.SetSpinnerState(context.get(), s);
  plant.get_rpm_cmd_input_port().FixValue(context.get(), rpm_cmd);
  plant.get_wind_input_port().FixValue(context.get(), Vector3d::Zero());
  systems::Simulator sim(plant, std::move(context));
  systems::IntegratorConfig config;
  config.variable.rtol = 1e-12;
  config.variable.atol = 1e-13;
  sim.set_integrator(systems::MakeIntegrator("arkode-verner", config));
  sim.AdvanceTo(t_end);
  const SpinnerState end = plant.GetSpinnerState(sim.get_context());

  const Quaterniond q_ref = S::Attitude(x);
  EXPECT_LT((end.p_W - S::Position(x)).norm(), 1e-6) << "p " << end.p_W.transpose();
  EXPECT_LT(end.q_WB.angularDistance(q_ref), 1e-6);
  EXPECT_LT((end.v_W - S::Velocity(x)).norm(), 1e-6);
  EXPECT_LT((end.w_B - S::AngularVelocity(x)).norm(), 1e-6);
  EXPECT_LT((end.rotor_rpm - x.segment<3>(PaperEquations::kRpm)).norm(), 1e-6);
  // The run did move: it is not a trivial agreement.
  EXPECT_GT((end.p_W - p0).norm(), 0.3);
  EXPECT_GT(end.q_WB.angularDistance(q0), 1.0);
}

// --- Conservation and gyroscopics --------------------------------------------------------

TEST(SpinnerPlantTest, TorqueFreeBodyConservesEnergyAndAngularMomentum) {
  SpinnerParams p = PaperModel();
  p.gravity_m_s2 = 0.0;
  p.drag_kg_s.setZero();
  p.rotor_gyroscopics = true;
  const SpinnerPlant plant(p);
  auto context = plant.CreateDefaultContext();
  SpinnerState s;
  s.q_WB = Quaterniond(Eigen::AngleAxisd(0.4, Vector3d(1, 1, 0).normalized()));
  s.v_W = Vector3d(0.3, -0.1, 0.2);
  s.w_B = Vector3d(1.5, -2.0, 9.3);  // tumbling about all three axes
  plant.SetSpinnerState(context.get(), s);  // rotors stopped and commanded to stay so
  plant.get_rpm_cmd_input_port().FixValue(context.get(), Vector3d::Zero());
  plant.get_wind_input_port().FixValue(context.get(), Vector3d::Zero());
  const double e0 = plant.CalcKineticEnergy(*context);
  const Eigen::Matrix<double, 6, 1> h0 = plant.CalcMomentumWorld(*context);
  systems::Simulator sim(plant, std::move(context));
  systems::IntegratorConfig config;
  config.variable.rtol = 1e-10;
  config.variable.atol = 1e-12;
  sim.set_integrator(systems::MakeIntegrator("arkode-dp", config));
  sim.AdvanceTo(5.0);
  const double e1 = plant.CalcKineticEnergy(sim.get_context());
  const Eigen::Matrix<double, 6, 1> h1 = plant.CalcMomentumWorld(sim.get_context());
  EXPECT_LT(std::abs(e1 - e0) / e0, 1e-8);
  EXPECT_LT((h1 - h0).norm() / h0.norm(), 1e-8);
  // ...and the rotors stayed put relative to the airframe.
  EXPECT_LT(plant.GetSpinnerState(sim.get_context()).rotor_rpm.norm(), 1e-6);
}

TEST(SpinnerPlantTest, GyroscopicTorqueOfTheRotorsFollowsTheRightHandRule) {
  SpinnerParams p = PaperModel();
  p.rotor_gyroscopics = true;
  p.gravity_m_s2 = 0.0;
  const SpinnerPlant plant(p);
  const Vector3d rpm = DefaultSpinnerParams().CalcHoverRpm();  // balanced moments
  const double q_rate = 2.0;  // pitch rate, rad/s
  auto context = HoverContext(plant, rpm);
  plant.SetAngularVelocityBody(context.get(), Vector3d(0.0, q_rate, 0.0));
  const Eigen::Matrix<double, 6, 1> a = plant.CalcBodyAcceleration(*context, 0);
  // The rotors' angular momentum h = I_a sum spin_i w_i z_B (two turn clockwise:
  // h points down). Turning h about +y needs the torque w x h = q h_z x; with
  // none applied, the airframe rolls the other way: J_x alpha_x = -q h_z.
  double h_z = 0.0;
  for (int i = 0; i < 3; ++i) h_z += p.rotor_axial_inertia_kg_m2 * p.spin[i] * rpm[i] * kRpm;
  EXPECT_LT(h_z, 0.0);
  const double expected = -q_rate * h_z / p.inertia_kg_m2.x();  // > 0: rolls right
  EXPECT_GT(expected, 1.0);
  // Thrust (trimmed) exerts no roll torque, so this is the gyroscopic term alone.
  EXPECT_NEAR(a[0], expected, 1e-6 * std::abs(expected) + 1e-9);
  // Switched off, it is gone.
  const SpinnerPlant no_gyro(PaperModel());
  auto c2 = HoverContext(no_gyro, rpm);
  no_gyro.SetAngularVelocityBody(c2.get(), Vector3d(0.0, q_rate, 0.0));
  EXPECT_NEAR(no_gyro.CalcBodyAcceleration(*c2, 0)[0], 0.0, 1e-6);
}

TEST(SpinnerPlantTest, SpinningUpARotorTurnsTheAirframeTheOtherWay) {
  // The motor torque that accelerates a rotor reacts on the airframe: with no
  // aerodynamic torque yet (rotor at rest) the z angular momentum
  // J_zz w_z + I_a u_rel is conserved, so J_zz alpha_z = -I_a du_rel/dt.
  SpinnerParams p = PaperModel();
  p.rotor_gyroscopics = true;
  p.gravity_m_s2 = 0.0;
  const SpinnerPlant plant(p);
  auto context = plant.CreateDefaultContext();
  plant.SetSpinnerState(context.get(), SpinnerState());
  const double rpm = 12000.0;
  plant.get_rpm_cmd_input_port().FixValue(context.get(), Vector3d(rpm, 0.0, 0.0));
  plant.get_wind_input_port().FixValue(context.get(), Vector3d::Zero());
  const double u_dot = p.spin[0] * rpm * kRpm / p.motor_time_constant_s;  // rad/s^2, relative
  const double expected = -p.rotor_axial_inertia_kg_m2 * u_dot / p.inertia_kg_m2.z();
  const VectorXd alpha = plant.get_angular_acceleration_output_port().Eval(*context);
  EXPECT_NEAR(alpha[2], expected, 1e-9 * std::abs(expected));
  EXPECT_LT(alpha[2], 0.0);  // rotor 0 turns counter-clockwise: the airframe clockwise
}

// --- Motors, ground, outputs -----------------------------------------------------------------

TEST(SpinnerPlantTest, MotorsFollowTheCommandToFirstOrderWithinTheLimits) {
  SpinnerParams p = PaperModel();
  p.gravity_m_s2 = 0.0;
  const SpinnerPlant plant(p);
  auto context = plant.CreateDefaultContext();
  plant.SetSpinnerState(context.get(), SpinnerState());
  plant.get_rpm_cmd_input_port().FixValue(context.get(), Vector3d(10000.0, 50000.0, -300.0));
  plant.get_wind_input_port().FixValue(context.get(), Vector3d::Zero());
  systems::Simulator sim(plant, std::move(context));
  systems::IntegratorConfig config;
  config.variable.rtol = 1e-10;
  config.variable.atol = 1e-10;
  sim.set_integrator(systems::MakeIntegrator("arkode-dp", config));
  sim.AdvanceTo(p.motor_time_constant_s);
  const Vector3d rpm = plant.get_rotor_rpm_output_port().Eval(sim.get_context());
  const double f = 1.0 - std::exp(-1.0);
  EXPECT_NEAR(rpm[0], 10000.0 * f, 1e-3);
  EXPECT_NEAR(rpm[1], p.max_rpm * f, 1e-3);  // clamped to max_rpm
  EXPECT_NEAR(rpm[2], 0.0, 1e-6);            // clamped to min_rpm
}

TEST(SpinnerPlantTest, RestsOnTheGroundAndTakesOff) {
  const SpinnerParams p = DefaultSpinnerParams();
  const SpinnerPlant plant(p);
  auto context = plant.CreateDefaultContext();
  plant.SetRestingOnGround(context.get(), 1.0, 2.0, 0.5);
  plant.get_rpm_cmd_input_port().FixValue(context.get(), Vector3d::Zero());
  plant.get_wind_input_port().FixValue(context.get(), Vector3d::Zero());
  // At rest the feet carry the weight: no acceleration, the accelerometer reads g.
  const Eigen::Matrix<double, 6, 1> a = plant.CalcBodyAcceleration(*context, 0);
  EXPECT_LT(a.tail<3>().norm(), 0.02);
  const VectorXd f = plant.get_specific_force_output_port().Eval(*context);
  EXPECT_NEAR(f[2], p.gravity_m_s2, 0.02);

  systems::Simulator sim(plant, std::move(context));
  systems::IntegratorConfig config;
  config.variable.rtol = 1e-6;
  sim.set_integrator(systems::MakeIntegrator("arkode-dp", config));
  sim.AdvanceTo(1.0);
  SpinnerState s = plant.GetSpinnerState(sim.get_context());
  EXPECT_NEAR(s.p_W.z(), p.gear_height_m - p.mass_kg * p.gravity_m_s2 / (3 * p.ground.stiffness_n_m),
              2e-4);
  EXPECT_LT((s.p_W.head<2>() - Eigen::Vector2d(1.0, 2.0)).norm(), 1e-4);
  EXPECT_LT(s.w_B.norm(), 1e-3);

  // Full throttle: it leaves the ground; the friction held the yaw until then.
  auto& c = sim.get_mutable_context();
  plant.get_rpm_cmd_input_port().FixValue(&c, Vector3d::Constant(1.15 * p.CalcHoverRpm().mean()));
  sim.Initialize();
  sim.AdvanceTo(2.0);
  s = plant.GetSpinnerState(sim.get_context());
  EXPECT_GT(s.p_W.z(), p.gear_height_m + 0.1);
}

TEST(SpinnerPlantTest, StateOutputsAndPorts) {
  const SpinnerPlant plant(DefaultSpinnerParams());
  EXPECT_EQ(plant.get_rpm_cmd_input_port().size(), 3);
  EXPECT_EQ(plant.get_wind_input_port().size(), 3);
  EXPECT_EQ(plant.get_state_output_port().size(), S::kSize);
  EXPECT_EQ(plant.num_continuous_states(), 19);
  auto context = plant.CreateDefaultContext();
  SpinnerState s;
  s.p_W = Vector3d(1, 2, 3);
  s.q_WB = Quaterniond(Eigen::AngleAxisd(0.7, Vector3d(0.2, 0.3, 1).normalized()));
  s.v_W = Vector3d(-1, 0.5, 0.25);
  s.w_B = Vector3d(0.1, -0.2, 9.3);
  s.rotor_rpm = Vector3d(15000, 16000, 17000);
  plant.SetSpinnerState(context.get(), s);
  const VectorXd y = plant.get_state_output_port().Eval(*context);
  EXPECT_LT((S::Position(y) - s.p_W).norm(), 1e-15);
  EXPECT_LT(S::Attitude(y).angularDistance(s.q_WB), 1e-12);
  EXPECT_LT((S::Velocity(y) - s.v_W).norm(), 1e-15);
  EXPECT_LT((S::AngularVelocity(y) - s.w_B).norm(), 1e-12);
  EXPECT_LT((plant.get_rotor_rpm_output_port().Eval(*context) - s.rotor_rpm).norm(), 1e-9);
  EXPECT_LT((plant.get_position_output_port().Eval(*context) - s.p_W).norm(), 1e-15);
}

TEST(SpinnerPlantTest, WindBlowsTheVehicleAlongWithTheIdentifiedDrag) {
  SpinnerParams p = PaperModel();
  const SpinnerPlant plant(p);
  auto context = HoverContext(plant, p.CalcHoverRpm());
  plant.get_wind_input_port().FixValue(context.get(), Vector3d(2.0, 0.0, 0.0));
  const Eigen::Matrix<double, 6, 1> a = plant.CalcBodyAcceleration(*context, 0);
  EXPECT_NEAR(a[3], p.drag_kg_s.x() * 2.0 / p.mass_kg, 1e-9);
  // With rotor drag on, the hubs take part of D but the total stays D.
  SpinnerParams q = PaperModel();
  q.rotor_drag = true;
  const SpinnerPlant with_h(q);
  EXPECT_LT(with_h.body_drag_kg_s().x(), q.drag_kg_s.x());
  auto c2 = HoverContext(with_h, q.CalcHoverRpm());
  with_h.get_wind_input_port().FixValue(c2.get(), Vector3d(2.0, 0.0, 0.0));
  EXPECT_NEAR(with_h.CalcLoads(*c2).Total().force.x(), q.drag_kg_s.x() * 2.0, 2e-3);
}

// --- Bad input ---------------------------------------------------------------------------

study::Config DefaultConfig() {
  return study::Config::FromDefaults(DefaultSpinnerYaml());
}

TEST(SpinnerParamsTest, DefaultsAreThePapersValues) {
  const SpinnerParams p = DefaultSpinnerParams();
  EXPECT_EQ(p.mass_kg, 1.15);
  EXPECT_EQ(p.inertia_kg_m2, Vector3d(5.59e-3, 5.77e-3, 6.05e-3));
  EXPECT_EQ(p.drag_kg_s, Vector3d(0.48, 0.50, 0.65));
  EXPECT_EQ(p.thrust_coeff_n_per_rpm2, 1.41e-8);
  EXPECT_EQ(p.torque_coeff_m, 0.015);
  EXPECT_EQ(p.plate.length_m, 0.077);
  const vehicle::VehicleModel model = MakeVehicleModel(p);
  Eigen::Matrix<double, 4, 3> paper;
  paper << 1, 1, 1, 0, 0.108, -0.108, -0.125, 0.063, 0.063, -0.015, 0.015, 0.015;
  EXPECT_LT((model.CalcFullAllocationMatrix() - paper).norm(), 1e-15);
  // The controllers' model is the plant's nominal one, field by field.
  EXPECT_EQ(model.mass_kg, p.mass_kg);
  EXPECT_EQ(model.gravity_m_s2, p.gravity_m_s2);
  EXPECT_EQ(model.inertia_kg_m2, p.inertia_kg_m2);
  EXPECT_EQ(model.drag_kg_s, p.drag_kg_s);
  for (size_t i = 0; i < 3; ++i) EXPECT_EQ(model.rotor_xy_m[i], p.rotor_xy_m[i]);
  EXPECT_EQ(model.spin, p.spin);
  EXPECT_EQ(model.thrust_coeff_n_per_rpm2, p.thrust_coeff_n_per_rpm2);
  EXPECT_EQ(model.torque_coeff_m, p.torque_coeff_m);
  EXPECT_EQ(model.min_rpm, p.min_rpm);
  EXPECT_EQ(model.max_rpm, p.max_rpm);
  EXPECT_EQ(model.motor_time_constant_s, p.motor_time_constant_s);
  EXPECT_NO_THROW(vehicle::ValidateVehicleModel(model));
}

TEST(SpinnerParamsTest, UnknownKeyIsRejectedNamingIt) {
  study::Config c = DefaultConfig();
  const std::string e = MessageOf([&] { c.MergeYaml("spinner:\n  airframe:\n    masss_kg: 1.2\n", "bad.yaml"); });
  EXPECT_NE(e.find("spinner.airframe.masss_kg"), std::string::npos) << e;
  // A schema that itself has an extra key (e.g. an edited copy of spinner.yaml).
  const std::string yaml = std::string(DefaultSpinnerYaml()) + "  extra:\n    thing: 1.0\n";
  const study::Config edited = study::Config::FromDefaults(yaml);
  const std::string e2 = MessageOf([&] { LoadSpinnerParams(edited.Sub("spinner")); });
  EXPECT_NE(e2.find("unknown config key 'spinner.extra'"), std::string::npos) << e2;
  const std::string yaml3 = std::string(DefaultSpinnerYaml()) + "    tip_speed: 1.0\n";
  const std::string e3 = MessageOf(
      [&] { LoadSpinnerParams(study::Config::FromDefaults(yaml3).Sub("spinner")); });
  EXPECT_NE(e3.find("unknown config key 'spinner.ground.tip_speed'"), std::string::npos) << e3;
}

TEST(SpinnerParamsTest, NegativeMassIsRejectedNamingIt) {
  study::Config c = DefaultConfig();
  c.Set("spinner.airframe.mass_kg", "-1.15");
  const std::string e = MessageOf([&] { LoadSpinnerParams(c.Sub("spinner")); });
  EXPECT_NE(e.find("spinner.airframe.mass_kg"), std::string::npos) << e;
  EXPECT_NE(e.find("must be positive"), std::string::npos) << e;
  EXPECT_NE(e.find("--set spinner.airframe.mass_kg=-1.15"), std::string::npos) << e;
  EXPECT_THROW(LoadSpinnerParams(c.Sub("spinner")), study::ConfigError);
}

TEST(SpinnerParamsTest, NonPositiveDefiniteInertiaIsRejectedNamingIt) {
  for (const char* bad : {"[5.59, 5.77, -6.05]", "[5.59, 0.0, 6.05]", "[1.0, 1.0, 6.05]"}) {
    study::Config c = DefaultConfig();
    c.Set("spinner.airframe.inertia_g_m2", bad);
    const std::string e = MessageOf([&] { LoadSpinnerParams(c.Sub("spinner")); });
    EXPECT_NE(e.find("spinner.airframe.inertia_g_m2"), std::string::npos) << bad << ": " << e;
  }
  // In code, the same rule with the key.
  SpinnerParams p = DefaultSpinnerParams();
  p.inertia_kg_m2.z() = -1e-3;
  const std::string e = MessageOf([&] { SpinnerPlant plant(p); });
  EXPECT_NE(e.find("airframe.inertia_g_m2"), std::string::npos) << e;
  EXPECT_NE(e.find("positive definite"), std::string::npos) << e;
}

TEST(SpinnerParamsTest, OtherBadValuesAreRejectedNamingThem) {
  const std::pair<const char*, const char*> cases[] = {
      {"spinner.rotors.spin", "[1, 1, 0.5]"},
      {"spinner.rotors.xy_m", "[0.1, 0.0, 0.2, 0.0, 0.3, 0.0]"},
      {"spinner.rotors.xy_m", "[0.1, 0.0]"},
      {"spinner.motors.min_rpm", "30000.0"},
      {"spinner.motors.time_constant_s", "0.0"},
      {"spinner.plates.width_m", "-0.02"},
      {"spinner.ground.stiffness_n_m", "0.0"},
      {"spinner.rotors.mass_kg", "0.5"},
  };
  for (const auto& [key, value] : cases) {
    study::Config c = DefaultConfig();
    c.Set(key, value);
    const std::string e = MessageOf([&] { LoadSpinnerParams(c.Sub("spinner")); });
    EXPECT_NE(e.find(key), std::string::npos) << key << "=" << value << ": " << e;
  }
}

}  // namespace
}  // namespace spinner::physics
