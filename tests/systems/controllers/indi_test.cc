#include "spinner/systems/controllers/indi.h"

#include <gtest/gtest.h>

#include <cmath>
#include <complex>
#include <functional>
#include <limits>
#include <memory>
#include <string>

#include <Eigen/LU>

#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/framework/state.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

using ::spinner::testing::MessageOf;

// The paper's vehicle as the controller models it.
vehicle::VehicleModel Model() { return physics::MakeVehicleModel(physics::DefaultSpinnerParams()); }

// Rows T, tau_x, tau_y of Eq. 5 written out from the hubs (x_i, y_i): the moments of thrusts
// along z_B, independent of the model's own matrix.
Eigen::Matrix3d RowsFromHubs(const physics::SpinnerParams& v) {
  Eigen::Matrix3d m;
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector2d& r = v.rotor_xy_m[static_cast<size_t>(i)];
    m(0, i) = 1.0;
    m(1, i) = r.y();
    m(2, i) = -r.x();
  }
  return m;
}

// Runs the block's periodic discrete update once on its own context.
void Step(const Indi& indi, Context* context) {
  DiscreteValues next = context->get_discrete_state();
  indi.periodic_events().at(0).discrete(*context, &next);
  context->get_mutable_discrete_state().SetFrom(next);
}

void SetInputs(const Indi& indi, Context* context, const Vector3d& thrusts_ref,
               const Vector3d& wdot_ref, const Vector3d& gyro, const Vector3d& rpm_meas) {
  indi.get_thrusts_ref_input_port().FixValue(context, thrusts_ref);
  indi.get_wdot_ref_input_port().FixValue(context, wdot_ref);
  indi.get_gyro_input_port().FixValue(context, gyro);
  indi.get_rpm_meas_input_port().FixValue(context, rpm_meas);
}

Vector3d RpmOf(const Vector3d& u, double k_t) { return (u / k_t).cwiseSqrt(); }

TEST(IndiTest, FilterHasUnitDcGainAndTheClosedFormStepResponse) {
  const IndiParams p;
  const LowPassCoefficients c = CalcTustinLowPass(p.filter_cutoff_hz, p.filter_damping,
                                                  p.update_rate_hz);
  EXPECT_NEAR((c.b0 + c.b1 + c.b2) / (1.0 + c.a1 + c.a2), 1.0, 1e-12);

  // Closed form of the step response from rest: Y(z) = H(z) z / (z - 1), so for
  // k >= 0, y_k = H(1) + 2 Re(R p^k) with p a pole of H and
  // R = N(p) / ((p - conj(p)) (p - 1)), N(z) = b0 z^2 + b1 z + b2.
  using C = std::complex<double>;
  const C disc = std::sqrt(C(c.a1 * c.a1 - 4.0 * c.a2, 0.0));
  const C pole = 0.5 * (-c.a1 + disc);
  ASSERT_GT(std::abs(pole.imag()), 0.0);  // zeta = 0.7: underdamped
  ASSERT_LT(std::abs(pole), 1.0);
  const C residue = (c.b0 * pole * pole + c.b1 * pole + c.b2) /
                    ((pole - std::conj(pole)) * (pole - 1.0));
  double s1 = 0.0, s2 = 0.0;
  double max_y = 0.0;
  for (int k = 0; k < 300; ++k) {
    const double y = StepLowPass(c, 1.0, &s1, &s2);
    const double expected = 1.0 + 2.0 * (residue * std::pow(pole, k)).real();
    ASSERT_NEAR(y, expected, 1e-12) << "k = " << k;
    max_y = std::max(max_y, y);
  }
  EXPECT_NEAR(StepLowPass(c, 1.0, &s1, &s2), 1.0, 1e-9);
  // zeta = 0.7 overshoots by about 4.6 % in continuous time.
  EXPECT_GT(max_y, 1.02);
  EXPECT_LT(max_y, 1.07);
}

TEST(IndiTest, WithWdotRefEqualToTheFilteredMeasurementTauDIsTauF) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const Indi indi(physics::MakeVehicleModel(vehicle));
  auto context = indi.CreateDefaultContext();
  // Rotors off hover by a roll/pitch torque, and a constant angular acceleration.
  const Vector2d tau_meas(0.012, -0.02);
  const Vector3d u_meas = vehicle.CalcHoverThrusts() +
                          indi.allocation_matrix().inverse() * Vector3d(0.0, 0.012, -0.02);
  const Vector3d rpm_meas = RpmOf(u_meas, vehicle.thrust_coeff_n_per_rpm2);
  const Vector3d alpha(3.0, -2.0, 0.5);
  for (int k = 0; k < 1000; ++k) {
    const Vector3d gyro = Vector3d(0.1, 0.2, 9.0) + alpha * (k * indi.period_s());
    SetInputs(indi, context.get(), u_meas, alpha, gyro, rpm_meas);
    Step(indi, context.get());
  }
  const Indi::Diagnostics d = indi.GetDiagnostics(*context);
  EXPECT_EQ(d.updates, 1000);
  EXPECT_EQ(d.rejected, 0);
  EXPECT_EQ(d.saturated, 0);
  EXPECT_NEAR((d.wdot_f - alpha.head<2>()).norm(), 0.0, 1e-8);
  EXPECT_NEAR((d.tau_f - tau_meas).norm(), 0.0, 1e-12);
  EXPECT_NEAR((d.tau_d - d.tau_f).norm(), 0.0, 1e-10);
  // So INDI hands back the rotor speeds it measured.
  const Eigen::VectorXd rpm_cmd = indi.get_rpm_cmd_output_port().Eval(*context);
  EXPECT_NEAR((rpm_cmd - rpm_meas).norm(), 0.0, 1e-4);

  // A 1 rad/s^2 roll acceleration shortfall adds J_xx N m of roll torque (Eq. 13).
  SetInputs(indi, context.get(), u_meas, alpha + Vector3d(1.0, 0.0, 0.0),
            Vector3d(0.1, 0.2, 9.0) + alpha * (1000 * indi.period_s()), rpm_meas);
  Step(indi, context.get());
  const Indi::Diagnostics d2 = indi.GetDiagnostics(*context);
  EXPECT_NEAR(d2.tau_d.x() - d2.tau_f.x(), vehicle.inertia_kg_m2.x(), 1e-8);
  EXPECT_NEAR(d2.tau_d.y() - d2.tau_f.y(), 0.0, 1e-8);
}

TEST(IndiTest, FiltersStartAtSteadyStateAndStayInStep) {
  const Indi indi{Model()};
  auto context = indi.CreateDefaultContext();
  const Vector3d rpm_meas(16000, 17000, 15000);
  SetInputs(indi, context.get(), Vector3d::Constant(3.7), Vector3d::Zero(), Vector3d(1, 2, 3),
            rpm_meas);
  Step(indi, context.get());
  const Indi::Diagnostics d = indi.GetDiagnostics(*context);
  EXPECT_EQ(d.wdot_f, Vector2d::Zero());
  const Vector3d u_m = indi.model().thrust_coeff_n_per_rpm2 * rpm_meas.cwiseAbs2();
  EXPECT_NEAR((d.tau_f - (indi.allocation_matrix() * u_m).tail<2>()).norm(), 0.0, 1e-15);
}

// A roll/pitch rigid body (J wdot = tau_rotors + d) with first-order motors
// (30 ms), an unknown constant disturbance d and a rate loop wdot_ref = -k w:
// INDI's incremental law drives w to 0 although it never sees d.
TEST(IndiTest, RejectsAConstantUnknownTorqueInClosedLoop) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const Indi indi(physics::MakeVehicleModel(vehicle));
  auto context = indi.CreateDefaultContext();
  const Eigen::Matrix<double, 2, 3> rows = RowsFromHubs(vehicle).bottomRows<2>();
  const Vector2d J = vehicle.inertia_kg_m2.head<2>();
  const Vector2d disturbance(0.05, -0.03);  // N m, about 10 % of the tilt authority
  const double k = 5.0, tau_motor = vehicle.motor_time_constant_s, h = indi.period_s();
  const Vector3d u_ref = vehicle.CalcHoverThrusts();
  Vector3d rpm = vehicle.CalcHoverRpm();
  Vector2d w = Vector2d::Zero();
  double max_w = 0.0;
  for (int n = 0; n < 1500; ++n) {  // 3 s
    const Vector2d wdot_ref = -k * w;
    SetInputs(indi, context.get(), u_ref, Vector3d(wdot_ref.x(), wdot_ref.y(), 0.0),
              Vector3d(w.x(), w.y(), 9.0), rpm);
    Step(indi, context.get());
    const Vector3d cmd = indi.get_rpm_cmd_output_port().Eval(*context);
    for (int sub = 0; sub < 20; ++sub) {  // explicit Euler, 0.1 ms
      const double dt = h / 20.0;
      const Vector3d u = vehicle.thrust_coeff_n_per_rpm2 * rpm.cwiseAbs2();
      w += dt * (rows * u + disturbance).cwiseQuotient(J);
      rpm += dt * (cmd - rpm) / tau_motor;
    }
    max_w = std::max(max_w, w.norm());
  }
  EXPECT_GT(max_w, 1e-3);  // d did act before INDI cancelled it
  EXPECT_LT(w.norm(), 1e-3) << "max |w| " << max_w;
  const Indi::Diagnostics d = indi.GetDiagnostics(*context);
  EXPECT_NEAR((d.tau_f + disturbance).norm(), 0.0, 1e-4);  // rotors cancel d
  EXPECT_EQ(d.saturated, 0);
}

TEST(IndiTest, AllocationReproducesCollectiveAndTiltTorquesExactly) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const Indi indi(physics::MakeVehicleModel(vehicle));
  EXPECT_NEAR((indi.allocation_matrix() - RowsFromHubs(vehicle)).norm(), 0.0, 1e-15);
  for (const double T : {5.0, 11.28, 20.0}) {
    for (const Vector2d& tau : {Vector2d(0, 0), Vector2d(0.05, -0.03), Vector2d(-0.1, 0.08)}) {
      const Indi::Allocation a = indi.Allocate(T, tau);
      ASSERT_FALSE(a.saturated) << T << " " << tau.transpose();
      EXPECT_EQ(a.torque_scale, 1.0);
      const Vector3d back = indi.allocation_matrix() * a.thrust_n;
      EXPECT_NEAR(back[0], T, 1e-12);
      EXPECT_NEAR(back[1], tau.x(), 1e-14);
      EXPECT_NEAR(back[2], tau.y(), 1e-14);
    }
  }
}

TEST(IndiTest, YawIsNotAllocatedItFollowsFromTheThrusts) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const Indi indi(physics::MakeVehicleModel(vehicle));
  auto context = indi.CreateDefaultContext();
  const Vector3d rpm = vehicle.CalcHoverRpm();
  const Vector3d u_ref = vehicle.CalcHoverThrusts();
  SetInputs(indi, context.get(), u_ref, Vector3d(0.5, -0.5, 0.0), Vector3d(0, 0, 9), rpm);
  Step(indi, context.get());
  const Eigen::VectorXd a = indi.get_rpm_cmd_output_port().Eval(*context);
  auto other = indi.CreateDefaultContext();
  SetInputs(indi, other.get(), u_ref, Vector3d(0.5, -0.5, 100.0), Vector3d(0, 0, 9), rpm);
  Step(indi, other.get());
  EXPECT_EQ(indi.get_rpm_cmd_output_port().Eval(*other), a);  // wdot_ref z has no effect
  // The yaw torque is whatever the yaw row of Eq. 5 gives for the chosen thrusts.
  const Vector3d u = indi.GetDiagnostics(*context).thrust_cmd_n;
  const double tau_z = indi.model().CalcFullAllocationMatrix().row(3).dot(u);
  EXPECT_NEAR(tau_z, vehicle.torque_coeff_m * (-u[0] + u[1] + u[2]), 1e-15);
  EXPECT_GT(tau_z, 0.0);
}

TEST(IndiTest, SaturationStaysWithinLimitsAndKeepsTheCollective) {
  vehicle::VehicleModel p = Model();
  p.min_rpm = 4000.0;
  const Indi indi(p);
  const double k_t = p.thrust_coeff_n_per_rpm2;
  const double u_min = k_t * p.min_rpm * p.min_rpm, u_max = k_t * p.max_rpm * p.max_rpm;

  // Hover collective, a huge roll/pitch torque: the collective stays, the torque
  // keeps its direction at the largest scale that fits (one rotor at a limit).
  const double T = 11.28;
  const Vector2d tau(3.0, -2.0);
  const Indi::Allocation a = indi.Allocate(T, tau);
  EXPECT_TRUE(a.saturated);
  EXPECT_GT(a.torque_scale, 0.0);
  EXPECT_LT(a.torque_scale, 1.0);
  const Vector3d back = indi.allocation_matrix() * a.thrust_n;
  EXPECT_NEAR(back[0], T, 1e-12);
  EXPECT_NEAR((back.tail<2>() - a.torque_scale * tau).norm(), 0.0, 1e-12);
  const double at_limit = std::min((a.thrust_n.array() - u_min).abs().minCoeff(),
                                   (a.thrust_n.array() - u_max).abs().minCoeff());
  EXPECT_LT(at_limit, 1e-12);

  // A collective beyond what the rotors can give is clamped to it.
  const Indi::Allocation high = indi.Allocate(100.0, Vector2d(0.01, 0.0));
  EXPECT_TRUE(high.saturated);
  EXPECT_LT(high.collective_n, 100.0);
  EXPECT_NEAR(high.thrust_n.maxCoeff(), u_max, 1e-12);

  // A sweep, including absurd values: always within the limits.
  for (const double Tc : {-10.0, 0.0, 0.5, 5.0, 11.28, 25.0, 33.0, 1e6}) {
    for (const Vector2d& t : {Vector2d(0, 0), Vector2d(0.3, 0.0), Vector2d(-1.0, 2.0),
                              Vector2d(1e6, -1e6), Vector2d(0.0, -0.5)}) {
      const Indi::Allocation s = indi.Allocate(Tc, t);
      EXPECT_GE(s.thrust_n.minCoeff(), u_min) << Tc << " " << t.transpose();
      EXPECT_LE(s.thrust_n.maxCoeff(), u_max) << Tc << " " << t.transpose();
      if (Tc >= 5.0 && Tc <= 25.0) {
        EXPECT_NEAR(s.thrust_n.sum(), Tc, 1e-9) << "feasible collective kept";
      }
    }
  }

  // Through the block: rpm_cmd within [min_rpm, max_rpm].
  auto context = indi.CreateDefaultContext();
  SetInputs(indi, context.get(), Vector3d::Constant(30.0), Vector3d(1e4, -1e4, 0),
            Vector3d::Zero(), Vector3d::Constant(20000));
  for (int k = 0; k < 10; ++k) Step(indi, context.get());
  const Eigen::VectorXd rpm = indi.get_rpm_cmd_output_port().Eval(*context);
  EXPECT_GE(rpm.minCoeff(), p.min_rpm);
  EXPECT_LE(rpm.maxCoeff(), p.max_rpm);
  EXPECT_EQ(indi.GetDiagnostics(*context).saturated, 10);
}

TEST(IndiTest, HoverGivesAbout16300Rpm) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const Indi indi(physics::MakeVehicleModel(vehicle));
  const double per_rotor = vehicle.mass_kg * vehicle.gravity_m_s2 / 3.0;
  const double rpm = std::sqrt(per_rotor / vehicle.thrust_coeff_n_per_rpm2);
  EXPECT_NEAR(rpm, 16331.0, 1.0);
  auto context = indi.CreateDefaultContext();
  SetInputs(indi, context.get(), Vector3d::Constant(per_rotor), Vector3d::Zero(),
            Vector3d(0, 0, 9.0), vehicle.CalcHoverRpm());
  Step(indi, context.get());
  const Eigen::VectorXd cmd = indi.get_rpm_cmd_output_port().Eval(*context);
  EXPECT_NEAR((cmd - vehicle.CalcHoverRpm()).norm(), 0.0, 1e-6);
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(cmd[i], 16300.0, 200.0);
}

TEST(IndiTest, NonFiniteInputsHoldTheLastCommandAndAreCounted) {
  const Indi indi{Model()};
  auto context = indi.CreateDefaultContext();
  EXPECT_EQ(indi.get_rpm_cmd_output_port().Eval(*context), Eigen::VectorXd::Zero(3));
  const Vector3d rpm(16000, 16500, 16200);
  SetInputs(indi, context.get(), Vector3d::Constant(3.7), Vector3d::Zero(), Vector3d::Zero(), rpm);
  Step(indi, context.get());
  const Eigen::VectorXd held = indi.get_rpm_cmd_output_port().Eval(*context);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  SetInputs(indi, context.get(), Vector3d::Constant(3.7), Vector3d::Zero(), Vector3d(nan, 0, 0),
            rpm);
  Step(indi, context.get());
  SetInputs(indi, context.get(), Vector3d(3.7, nan, 3.7), Vector3d::Zero(), Vector3d::Zero(), rpm);
  Step(indi, context.get());
  SetInputs(indi, context.get(), Vector3d::Constant(3.7),
            Vector3d(0, std::numeric_limits<double>::infinity(), 0), Vector3d::Zero(), rpm);
  Step(indi, context.get());
  EXPECT_EQ(indi.get_rpm_cmd_output_port().Eval(*context), held);
  EXPECT_EQ(indi.get_status_output_port().Eval(*context), Eigen::Vector3d(4, 3, 0));
  // Finite but absurd: still a finite command within the limits.
  SetInputs(indi, context.get(), Vector3d::Constant(1e300), Vector3d::Constant(1e300),
            Vector3d::Constant(1e300), Vector3d::Constant(1e300));
  Step(indi, context.get());
  const Eigen::VectorXd out = indi.get_rpm_cmd_output_port().Eval(*context);
  EXPECT_TRUE(out.allFinite());
  EXPECT_LE(out.maxCoeff(), indi.model().max_rpm);
  EXPECT_GE(out.minCoeff(), indi.model().min_rpm);
}

TEST(IndiTest, UpdatesAtItsRateInASimulator) {
  for (const double rate : {500.0, 200.0}) {
    IndiParams p;
    p.update_rate_hz = rate;
    const Indi indi(Model(), p);
    Simulator simulator(indi);
    SetInputs(indi, &simulator.get_mutable_context(), Vector3d::Constant(3.7), Vector3d::Zero(),
              Vector3d::Zero(), Vector3d::Constant(16000));
    simulator.AdvanceTo(1.0);
    EXPECT_EQ(simulator.get_statistics().discrete_updates, static_cast<long long>(rate));
    EXPECT_EQ(indi.get_status_output_port().Eval(simulator.get_context())[0], rate);
  }
}

TEST(IndiTest, RejectsBadParameters) {
  IndiParams p;
  p.update_rate_hz = 100.0;
  const std::string slow = MessageOf([&] { Indi indi(Model(), p); });
  EXPECT_NE(slow.find("update_rate_hz"), std::string::npos) << slow;
  EXPECT_NE(slow.find(">= 200 Hz"), std::string::npos) << slow;
  EXPECT_NE(slow.find("100"), std::string::npos) << slow;
  p = IndiParams{};
  p.filter_cutoff_hz = 300.0;
  EXPECT_NE(MessageOf([&] { Indi indi(Model(), p); }).find("IndiParams: filter_cutoff_hz"), std::string::npos);
  vehicle::VehicleModel m = Model();
  m.rotor_xy_m[0] = Eigen::Vector2d(-0.3, 0.0);  // CoM outside the rotor triangle
  EXPECT_NE(MessageOf([&] { Indi indi(m); }).find("VehicleModel: rotor_xy_m"), std::string::npos);
  m = Model();
  m.min_rpm = 30000.0;
  EXPECT_NE(MessageOf([&] { Indi indi(m); }).find("VehicleModel: min_rpm"), std::string::npos);
}

}  // namespace
}  // namespace spinner::systems
