#include "spinner/systems/controllers/nmpc.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/optimization/shooting_discretization.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/physics/spinner_plant.h"
#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/planning/reference.h"
#include "spinner/systems/planning/trajectory_source.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/nmpc_model_plant.h"

namespace spinner::systems {
namespace {

using ModelPlant = ::spinner::testing::NmpcModelPlant;  // the NMPC's model as the plant

using Eigen::Vector3d;
using Eigen::Vector4d;
using S = vehicle::BodyState;
using State13 = S::Vector<double>;

constexpr double kSpinRate = 9.3;  // the paper's steady spin, rad/s

// The paper's vehicle as the controller models it (configs/spinner.yaml).
vehicle::VehicleModel Vehicle() { return physics::MakeVehicleModel(physics::DefaultSpinnerParams()); }

// The prediction model with the yaw damping of the paper's steady spin.
NmpcModel TestModel() {
  return NmpcModel(Vehicle(), CalcYawDampingForSpinRate(Vehicle(), kSpinRate));
}

// The signed steady yaw rate of the model's hover: tau_z(hover) = c_psi w_z.
double SteadyYawRate(const NmpcModel& m) {
  return m.Torque<double>(m.vehicle().CalcHoverThrusts())[2] / m.yaw_damping_n_m_s();
}

// Default gains, the model's yaw damping, and a CPU time limit far above any solve so that
// no assertion depends on the machine's speed or load.
NmpcParams TestParams() {
  NmpcParams p;
  p.yaw_damping_n_m_s = TestModel().yaw_damping_n_m_s();
  p.max_solve_time_s = 2.0;
  return p;
}

State13 HoverState(const Vector3d& p, double yaw_rate, double yaw = 0.0) {
  S s;
  s.p_W = p;
  s.q_WB = Eigen::Quaterniond(std::cos(0.5 * yaw), 0.0, 0.0, std::sin(0.5 * yaw));
  s.w_B.z() = yaw_rate;
  return s.ToVector();
}

planning::ReferenceHorizon HoverHorizon(const NmpcParams& p, const Vector3d& position,
                                        int points = -1, double dt = -1.0) {
  planning::ReferenceHorizon h;
  h.dt_s = dt > 0.0 ? dt : p.stage_dt_s;
  const int n = points > 0 ? points : p.horizon_stages + 1;
  for (int k = 0; k < n; ++k) {
    planning::ReferencePoint r;
    r.time_s = k * h.dt_s;
    r.position = position;
    r.collective_thrust_n = Vehicle().mass_kg * Vehicle().gravity_m_s2;
    h.points.push_back(r);
  }
  return h;
}

Vector3d Stats3(const Eigen::VectorXd& stats) {
  return Vector3d(stats[NmpcStats::kSolves], stats[NmpcStats::kFailures], stats[NmpcStats::kStatus]);
}

// ---------------------------------------------------------------------------------------
// The model.

TEST(NmpcModelTest, HoverThrustsAtTheSteadySpinAreAnEquilibrium) {
  const NmpcModel model = TestModel();
  const vehicle::VehicleModel& m = model.vehicle();
  const Vector3d u = m.CalcHoverThrusts();
  EXPECT_NEAR(u.sum(), m.mass_kg * m.gravity_m_s2, 1e-12);
  const Vector3d tau = model.Torque<double>(u);
  EXPECT_NEAR(tau[0], 0.0, 1e-14);
  EXPECT_NEAR(tau[1], 0.0, 1e-14);
  const double wz = SteadyYawRate(model);
  EXPECT_NEAR(std::abs(wz), kSpinRate, 1e-12);
  for (double yaw : {0.0, 0.7, -2.4}) {
    const State13 x = HoverState(Vector3d(0.3, -1.0, 2.0), wz, yaw);
    const State13 xdot = model.Dynamics<double>(x, u);
    EXPECT_LT(S::Position(xdot).cwiseAbs().maxCoeff(), 1e-12);   // p' = v = 0
    EXPECT_LT(S::Velocity(xdot).cwiseAbs().maxCoeff(), 1e-12) << "v' at yaw " << yaw;
    EXPECT_LT(S::AngularVelocity(xdot).cwiseAbs().maxCoeff(), 1e-12) << "w' at yaw " << yaw;
    // q' = 1/2 q (x) (0, 0, 0, w_z): a pure spin.
    const Vector4d qdot = 0.5 * QuaternionProduct<double>(S::QuaternionCoeffs(x), Vector4d(0, 0, 0, wz));
    EXPECT_LT((S::QuaternionCoeffs(xdot) - qdot).cwiseAbs().maxCoeff(), 1e-15);
  }
  // A disturbance acceleration adds to v' and nothing else.
  NmpcModel disturbed = model;
  const Vector3d d(0.3, -0.2, 0.5);
  disturbed.set_disturbance(d);
  const State13 x = HoverState(Vector3d::Zero(), wz);
  const State13 diff = disturbed.Dynamics<double>(x, u) - model.Dynamics<double>(x, u);
  EXPECT_LT((S::Velocity(diff) - d).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(S::Position(diff), Vector3d::Zero());
  EXPECT_EQ(S::QuaternionCoeffs(diff), Vector4d::Zero());
  EXPECT_EQ(S::AngularVelocity(diff), Vector3d::Zero());
  // Without the damping the same hover spins up at tau_z / J_zz.
  const NmpcModel undamped(m, 0.0);
  const State13 xdot = undamped.Dynamics<double>(HoverState(Vector3d::Zero(), wz), u);
  EXPECT_NEAR(S::AngularVelocity(xdot).z(), tau[2] / m.inertia_kg_m2[2], 1e-12);
}

TEST(NmpcModelTest, DynamicsAutoDiffJacobianMatchesCentralDifferences) {
  const NmpcModel model = TestModel();
  std::mt19937 gen(7);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  constexpr int NZ = NmpcModel::NX + NmpcModel::NU;
  for (int trial = 0; trial < 5; ++trial) {
    Eigen::Matrix<double, NZ, 1> z;
    for (int i = 0; i < NZ; ++i) z[i] = uni(gen);
    S::QuaternionCoeffs(z).normalize();
    S::AngularVelocity(z).z() += 9.0;
    z.tail<3>() += Vector3d(3.0, 4.0, 4.0);
    auto f = [&model](const auto& zz) {
      using T = typename std::decay_t<decltype(zz)>::Scalar;
      return model.Dynamics<T>(Eigen::Matrix<T, NmpcModel::NX, 1>(zz.template head<NmpcModel::NX>()),
                               Eigen::Matrix<T, 3, 1>(zz.template tail<3>()));
    };
    Eigen::Matrix<double, NmpcModel::NX, NZ> jac;
    const State13 y = optimization::EvalWithJacobian<NZ, NmpcModel::NX>(f, z, &jac);
    EXPECT_LT((y - f(z)).cwiseAbs().maxCoeff(), 1e-14);
    const double h = 1e-6;
    for (int j = 0; j < NZ; ++j) {
      Eigen::Matrix<double, NZ, 1> zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      const State13 fd = (f(zp) - f(zm)) / (2 * h);
      EXPECT_LT((jac.col(j) - fd).cwiseAbs().maxCoeff(), 1e-7 * (1.0 + fd.cwiseAbs().maxCoeff()))
          << "trial " << trial << " column " << j;
    }
    // And through the RK4 discretization.
    const optimization::ShootingDiscretization<NmpcModel> disc(model, 0.05, 2);
    Eigen::Matrix<double, NmpcModel::NX, NZ> jd;
    disc.DiscretizeWithJacobian(z.head<NmpcModel::NX>(), z.tail<3>(), &jd);
    for (int j = 0; j < NZ; ++j) {
      Eigen::Matrix<double, NZ, 1> zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      const State13 fd = (disc.Discretize<double>(zp.head<NmpcModel::NX>(), zp.tail<3>()) -
                          disc.Discretize<double>(zm.head<NmpcModel::NX>(), zm.tail<3>())) /
                         (2 * h);
      EXPECT_LT((jd.col(j) - fd).cwiseAbs().maxCoeff(), 1e-7 * (1.0 + fd.cwiseAbs().maxCoeff()))
          << "discretized, trial " << trial << " column " << j;
    }
  }
}

TEST(NmpcModelTest, AgreesWithSpinnerPlantWithoutItsExtraEffects) {
  physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  vehicle.rotor_drag = false;
  vehicle.inflow_correction = false;
  vehicle.plates_enabled = false;
  vehicle.ground_enabled = false;
  vehicle.rotor_gyroscopics = false;
  const physics::SpinnerPlant plant(vehicle);
  const NmpcModel model(physics::MakeVehicleModel(vehicle), 0.0);  // no plates: nothing damps the spin

  auto context = plant.CreateDefaultContext();
  plant.get_wind_input_port().FixValue(context.get(), Vector3d::Zero());
  std::mt19937 gen(17);
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const Vector3d hover_rpm = vehicle.CalcHoverRpm();
  for (int trial = 0; trial < 8; ++trial) {
    physics::SpinnerState s;
    s.p_W = Vector3d(uni(gen), uni(gen), 50.0 + uni(gen));  // far from any ground
    Eigen::Quaterniond q(gauss(gen), gauss(gen), gauss(gen), gauss(gen));
    if (trial < 4) q = Eigen::Quaterniond(Eigen::AngleAxisd(0.4 * uni(gen), Vector3d::UnitX()) *
                                          Eigen::AngleAxisd(0.4 * uni(gen), Vector3d::UnitY()) *
                                          Eigen::AngleAxisd(3.0 * uni(gen), Vector3d::UnitZ()));
    s.q_WB = q.normalized();
    s.v_W = 2.0 * Vector3d(uni(gen), uni(gen), uni(gen));
    s.w_B = Vector3d(2.0 * uni(gen), 2.0 * uni(gen), 9.3 + 2.0 * uni(gen));
    s.rotor_rpm = hover_rpm + 3000.0 * Vector3d(uni(gen), uni(gen), uni(gen));
    plant.SetSpinnerState(context.get(), s);
    plant.get_rpm_cmd_input_port().FixValue(context.get(), s.rotor_rpm);  // motors steady

    const Eigen::VectorXd x_port = plant.get_state_output_port().Eval(*context);
    State13 x;
    x << s.p_W, s.q_WB.w(), s.q_WB.x(), s.q_WB.y(), s.q_WB.z(), s.v_W, s.w_B;
    ASSERT_LT((x_port - x).cwiseAbs().maxCoeff(), 1e-12) << "state port layout";
    const Vector3d u = vehicle.thrust_coeff_n_per_rpm2 * s.rotor_rpm.cwiseProduct(s.rotor_rpm);
    const State13 xdot = model.Dynamics<double>(x, u);

    const Vector3d sf = plant.get_specific_force_output_port().Eval(*context);
    const Vector3d a_plant = s.q_WB.toRotationMatrix() * sf - Vector3d(0, 0, vehicle.gravity_m_s2);
    const Vector3d wdot_plant = plant.get_angular_acceleration_output_port().Eval(*context);
    const Vector3d a_model = S::Velocity(xdot), wdot_model = S::AngularVelocity(xdot);
    std::printf("trial %d |a_plant - a_model| %.2e |wdot_plant - wdot_model| %.2e (|wdot| %.2f)\n",
                trial, (a_plant - a_model).norm(), (wdot_plant - wdot_model).norm(),
                wdot_model.norm());
    EXPECT_LT((a_plant - a_model).norm(), 1e-6 * (1.0 + a_model.norm()))
        << "trial " << trial << " plant " << a_plant.transpose() << " model " << a_model.transpose();
    EXPECT_LT((wdot_plant - wdot_model).norm(), 1e-3 * (1.0 + wdot_model.norm()))
        << "trial " << trial << " plant " << wdot_plant.transpose() << " model "
        << wdot_model.transpose();
  }
}

// ---------------------------------------------------------------------------------------
// The block.

TEST(NmpcTest, OutputsBeforeTheFirstUpdateAreHoverThrusts) {
  const Nmpc nmpc(Vehicle(), TestParams());
  auto context = nmpc.CreateDefaultContext();
  const Eigen::VectorXd u = nmpc.get_thrusts_output_port().Eval(*context);
  EXPECT_LT((u - Vehicle().CalcHoverThrusts()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(nmpc.get_wdot_ref_output_port().Eval(*context), Eigen::VectorXd::Zero(3));
  EXPECT_EQ(nmpc.get_stats_output_port().Eval(*context), Eigen::VectorXd::Zero(NmpcStats::kSize));
  EXPECT_TRUE(nmpc.GetPlannedStates(*context).empty());
  EXPECT_NEAR(nmpc.min_thrust_n(), 0.0, 0.0);
  EXPECT_NEAR(nmpc.max_thrust_n(), 1.41e-8 * 28000.0 * 28000.0, 1e-12);
  // c = M^-1 (1, 0, 0): unit collective, zero roll/pitch torque.
  const Vector3d tau = nmpc.model().Torque<double>(nmpc.collective_split());
  EXPECT_NEAR(nmpc.collective_split().sum(), 1.0, 1e-14);
  EXPECT_NEAR(tau[0], 0.0, 1e-15);
  EXPECT_NEAR(tau[1], 0.0, 1e-15);
}

TEST(NmpcTest, NonFiniteStateIsRejectedAndTheOutputsStayFiniteAndBounded) {
  const NmpcParams p = TestParams();
  const Nmpc nmpc(Vehicle(), p);
  const double wz = SteadyYawRate(nmpc.model());
  const Vector3d target(0.0, 0.0, 1.0);
  const double nan = std::numeric_limits<double>::quiet_NaN();
  auto check_outputs = [&](const Context& c) {
    const Eigen::VectorXd u = nmpc.get_thrusts_output_port().Eval(c);
    EXPECT_TRUE(u.allFinite());
    EXPECT_GE(u.minCoeff(), nmpc.min_thrust_n());
    EXPECT_LE(u.maxCoeff(), nmpc.max_thrust_n());
    EXPECT_TRUE(nmpc.get_wdot_ref_output_port().Eval(c).allFinite());
  };
  {  // NaN on the very first update: hover thrusts, a failure.
    Simulator sim(nmpc);
    Context& c = sim.get_mutable_context();
    State13 x = HoverState(target, wz);
    S::Position(x).y() = nan;
    nmpc.get_state_input_port().FixValue(&c, x);
    nmpc.get_reference_input_port().FixValue(&c, HoverHorizon(p, target));
    nmpc.get_disturbance_input_port().FixValue(&c, Vector3d::Zero());
    sim.AdvanceTo(0.005);
    EXPECT_EQ(Stats3(nmpc.get_stats_output_port().Eval(c)), Vector3d(1, 1, -1));
    EXPECT_LT((Vector3d(nmpc.get_thrusts_output_port().Eval(c)) - Vehicle().CalcHoverThrusts())
                  .cwiseAbs().maxCoeff(), 1e-12);
    check_outputs(c);
  }
  Simulator sim(nmpc);
  Context& c = sim.get_mutable_context();
  nmpc.get_reference_input_port().FixValue(&c, HoverHorizon(p, target));
  nmpc.get_disturbance_input_port().FixValue(&c, Vector3d::Zero());
  nmpc.get_state_input_port().FixValue(&c, HoverState(target + Vector3d(0.1, 0, 0), wz));
  sim.AdvanceTo(0.005);  // the update at t = 0: a good solve
  Eigen::VectorXd stats = nmpc.get_stats_output_port().Eval(c);
  ASSERT_EQ(stats[NmpcStats::kFailures], 0.0);
  ASSERT_GE(stats[NmpcStats::kStatus], 0.0);
  ASSERT_FALSE(nmpc.GetPlannedStates(c).empty());
  check_outputs(c);
  const std::vector<std::function<void(State13*)>> corruptions = {
      [nan](State13* x) { S::Position(*x).x() = nan; },
      [](State13* x) { S::Velocity(*x).y() = std::numeric_limits<double>::infinity(); },
      [nan](State13* x) { S::AngularVelocity(*x).z() = nan; },
      [](State13* x) { S::QuaternionCoeffs(*x).setZero(); },          // |q| < 0.5
      [](State13* x) { S::QuaternionCoeffs(*x) *= 0.3; },
  };
  double t = 0.005;
  for (size_t i = 0; i < corruptions.size(); ++i) {
    State13 x = HoverState(target + Vector3d(0.1, 0, 0), wz);
    corruptions[i](&x);
    nmpc.get_state_input_port().FixValue(&c, x);
    t += 0.01;
    sim.AdvanceTo(t);
    stats = nmpc.get_stats_output_port().Eval(c);
    EXPECT_EQ(stats[NmpcStats::kSolves], 2.0 + static_cast<double>(i)) << "corruption " << i;
    EXPECT_EQ(stats[NmpcStats::kFailures], 1.0 + static_cast<double>(i)) << "corruption " << i;
    EXPECT_EQ(stats[NmpcStats::kStatus], -1.0) << "corruption " << i;
    check_outputs(c);
  }
  // A good state again: solved, no new failure.
  nmpc.get_state_input_port().FixValue(&c, HoverState(target, wz));
  t += 0.01;
  sim.AdvanceTo(t);
  stats = nmpc.get_stats_output_port().Eval(c);
  EXPECT_EQ(stats[NmpcStats::kFailures], static_cast<double>(corruptions.size()));
  EXPECT_GE(stats[NmpcStats::kStatus], 0.0);
  check_outputs(c);
  // A non-finite disturbance is taken as zero (nmpc.h): still a solve, not a failure.
  nmpc.get_disturbance_input_port().FixValue(&c, Vector3d(nan, 0.0, 0.0));
  t += 0.01;
  sim.AdvanceTo(t);
  stats = nmpc.get_stats_output_port().Eval(c);
  EXPECT_EQ(stats[NmpcStats::kFailures], static_cast<double>(corruptions.size()));
  EXPECT_GE(stats[NmpcStats::kStatus], 0.0);
  check_outputs(c);
}

// The horizon a viewer draws: the reference positions the last update planned against (node for
// node the input's), beside the plan's predicted positions, which start at the state.
TEST(NmpcTest, TheReferencePositionsAreTheLastUpdatesNodes) {
  const NmpcParams p = TestParams();
  const Nmpc nmpc(Vehicle(), p);
  const double wz = SteadyYawRate(nmpc.model());
  Simulator sim(nmpc);
  Context& c = sim.get_mutable_context();
  EXPECT_TRUE(nmpc.GetReferencePositions(c).empty());
  EXPECT_TRUE(std::isnan(nmpc.GetPlanTime(c)));
  planning::ReferenceHorizon h = HoverHorizon(p, Vector3d(0.0, 0.0, 1.0));
  for (std::size_t k = 0; k < h.points.size(); ++k) h.points[k].position.x() = 0.01 * static_cast<double>(k);
  nmpc.get_reference_input_port().FixValue(&c, h);
  nmpc.get_disturbance_input_port().FixValue(&c, Vector3d::Zero());
  const Vector3d start(0.05, 0.0, 1.0);
  nmpc.get_state_input_port().FixValue(&c, HoverState(start, wz));
  sim.AdvanceTo(0.015);  // updates at 0 and 0.01
  const std::vector<Vector3d> refs = nmpc.GetReferencePositions(c);
  ASSERT_EQ(refs.size(), static_cast<std::size_t>(p.horizon_stages) + 1);
  for (std::size_t k = 0; k < refs.size(); ++k) EXPECT_EQ(refs[k], h.points[k].position) << "node " << k;
  EXPECT_NEAR(nmpc.GetPlanTime(c), 0.01, 1e-12);
  const auto plan = nmpc.GetPlannedStates(c);
  ASSERT_EQ(plan.size(), refs.size());
  EXPECT_LT((plan.front().head<3>() - start).norm(), 1e-9);
}

TEST(NmpcTest, AReferenceOfTheWrongSizeOrDtThrowsNamingBoth) {
  const NmpcParams p = TestParams();
  const Nmpc nmpc(Vehicle(), p);
  for (const auto& [points, dt, got] :
       {std::tuple<int, double, std::string>{20, 0.05, "20 points at dt 0.05"},
        std::tuple<int, double, std::string>{22, 0.05, "22 points at dt 0.05"},
        std::tuple<int, double, std::string>{21, 0.04, "21 points at dt 0.04"}}) {
    Simulator sim(nmpc);
    Context& c = sim.get_mutable_context();
    nmpc.get_state_input_port().FixValue(&c, HoverState(Vector3d(0, 0, 1), 9.3));
    nmpc.get_reference_input_port().FixValue(&c, HoverHorizon(p, Vector3d(0, 0, 1), points, dt));
    nmpc.get_disturbance_input_port().FixValue(&c, Vector3d::Zero());
    EXPECT_MESSAGE(sim.AdvanceTo(0.005), got.c_str(), "needs 21 points at dt 0.05", "N = 20");
  }
  Simulator sim(nmpc);
  Context& c = sim.get_mutable_context();
  nmpc.get_state_input_port().FixValue(&c, HoverState(Vector3d(0, 0, 1), 9.3));
  nmpc.get_reference_input_port().FixValue(&c, HoverHorizon(p, Vector3d(0, 0, 1), 5));
  nmpc.get_disturbance_input_port().FixValue(&c, Vector3d::Zero());
  EXPECT_THROW(sim.AdvanceTo(0.005), std::runtime_error);
}

struct ClosedLoop {
  std::unique_ptr<Diagram> diagram;
  const Nmpc* nmpc = nullptr;
  const ModelPlant* plant = nullptr;
};

ClosedLoop MakeClosedLoop(const NmpcParams& p, const State13& x0, const Vector3d& target) {
  DiagramBuilder builder;
  ClosedLoop loop;
  auto* plant = builder.AddNamedSystem<ModelPlant>("plant", NmpcModel(Vehicle(), p.yaw_damping_n_m_s), x0);
  planning::TrajectorySourceParams sp;
  sp.horizon_steps = p.horizon_stages;
  sp.horizon_dt_s = p.stage_dt_s;
  auto* source = builder.AddNamedSystem<planning::TrajectorySource>(
      "trajectory", std::make_shared<planning::HoverTrajectory>(target), Vehicle(), sp);
  auto* nmpc = builder.AddNamedSystem<Nmpc>("nmpc", Vehicle(), p);
  auto* no_disturbance = builder.AddNamedSystem<Constant>("no_disturbance", Vector3d::Zero());
  builder.Connect(no_disturbance->get_output_port(0), nmpc->get_disturbance_input_port());
  builder.Connect(plant->get_output_port(0), nmpc->get_state_input_port());
  builder.Connect(source->get_horizon_output_port(), nmpc->get_reference_input_port());
  builder.Connect(nmpc->get_thrusts_output_port(), plant->get_input_port(0));
  loop.diagram = builder.Build();
  loop.nmpc = nmpc;
  loop.plant = plant;
  return loop;
}

TEST(NmpcTest, ThrustsStayWithinBoundsForAnImpossibleReference) {
  const NmpcParams p = TestParams();
  const double wz = SteadyYawRate(NmpcModel(Vehicle(), p.yaw_damping_n_m_s));
  for (double dz : {100.0, -100.0}) {
    const ClosedLoop loop = MakeClosedLoop(p, HoverState(Vector3d(0, 0, 1), wz),
                                           Vector3d(0.0, 0.0, 1.0 + dz));
    Simulator sim(*loop.diagram);
    double u_max_seen = 0.0, u_min_seen = 1e9;
    std::map<int, int> statuses;  // NlpStatus -> count
    for (int i = 1; i <= 100; ++i) {
      sim.AdvanceTo(0.01 * i);
      const Context& c = loop.diagram->GetSubsystemContext(*loop.nmpc, sim.get_context());
      const Eigen::VectorXd u = loop.nmpc->get_thrusts_output_port().Eval(c);
      ASSERT_TRUE(u.allFinite()) << "t " << 0.01 * i;
      ASSERT_GE(u.minCoeff(), loop.nmpc->min_thrust_n()) << "t " << 0.01 * i << " dz " << dz;
      ASSERT_LE(u.maxCoeff(), loop.nmpc->max_thrust_n()) << "t " << 0.01 * i << " dz " << dz;
      ASSERT_TRUE(loop.nmpc->get_wdot_ref_output_port().Eval(c).allFinite());
      ++statuses[static_cast<int>(loop.nmpc->get_stats_output_port().Eval(c)[NmpcStats::kStatus])];
      u_max_seen = std::max(u_max_seen, u.maxCoeff());
      u_min_seen = std::min(u_min_seen, u.minCoeff());
    }
    const Context& c = loop.diagram->GetSubsystemContext(*loop.nmpc, sim.get_context());
    const Eigen::VectorXd stats = loop.nmpc->get_stats_output_port().Eval(c);
    std::printf("[ reference %+.0f m ] thrusts in [%.3f, %.3f] N, failures %.0f/%.0f, statuses",
                dz, u_min_seen, u_max_seen, stats[NmpcStats::kFailures], stats[NmpcStats::kSolves]);
    for (const auto& [status, count] : statuses) std::printf(" %d:%d", status, count);
    std::printf("\n");
    // The bound is reached: it is the bound, not the cost, that limits the thrust.
    if (dz > 0) {
      EXPECT_NEAR(u_max_seen, loop.nmpc->max_thrust_n(), 1e-3);
    } else {
      EXPECT_NEAR(u_min_seen, loop.nmpc->min_thrust_n(), 1e-3);
    }
  }
}

TEST(NmpcTest, ConvergesOnItsOwnModelFromAnOffsetHover) {
  const NmpcParams p = TestParams();
  const double wz = SteadyYawRate(NmpcModel(Vehicle(), p.yaw_damping_n_m_s));
  const Vector3d target(0.0, 0.0, 1.0);
  const Vector3d offset = 0.5 * Vector3d(0.6, -0.6, 0.5).normalized();
  const ClosedLoop loop = MakeClosedLoop(p, HoverState(target + offset, wz, 0.4), target);
  Simulator sim(*loop.diagram);
  double err = 0.0;
  for (int i = 1; i <= 300; ++i) {
    sim.AdvanceTo(0.01 * i);
    const Context& pc = loop.diagram->GetSubsystemContext(*loop.plant, sim.get_context());
    const State13 x = pc.get_continuous_state_vector();
    err = (S::Position(x) - target).norm();
    if (i % 50 == 0) std::printf("t %.2f err %.4f w_z %.3f\n", 0.01 * i, err, S::AngularVelocity(x).z());
  }
  const Context& pc = loop.diagram->GetSubsystemContext(*loop.plant, sim.get_context());
  const State13 x = pc.get_continuous_state_vector();
  const Context& c = loop.diagram->GetSubsystemContext(*loop.nmpc, sim.get_context());
  const Eigen::VectorXd stats = loop.nmpc->get_stats_output_port().Eval(c);
  EXPECT_EQ(stats[NmpcStats::kSolves], 300.0);
  EXPECT_EQ(stats[NmpcStats::kFailures], 0.0);
  EXPECT_LT(err, 0.02) << "position error after 3 s";
  EXPECT_LT(S::Velocity(x).norm(), 0.05) << "speed after 3 s";
  // Level again (z_b . z_W) and still spinning at the steady rate.
  const Eigen::Quaterniond q = S::Attitude(x);
  EXPECT_GT(q.normalized().toRotationMatrix()(2, 2), std::cos(0.02));
  EXPECT_NEAR(S::AngularVelocity(x).z(), wz, 0.2);
  // The plan starts at the current state.
  const auto plan = loop.nmpc->GetPlannedStates(c);
  ASSERT_EQ(plan.size(), static_cast<size_t>(p.horizon_stages + 1));
}

// accept_iteration_limit (opt-in): one Ipopt iteration per warm solve, each used as the plan
// (status max_iterations, not a failure); the cold solve still converges. The loop still
// settles on its own model.
TEST(NmpcTest, AcceptIterationLimitUsesOneIterationPerWarmSolveAndConverges) {
  NmpcParams p = TestParams();
  p.max_iterations = 1;
  p.accept_iteration_limit = true;
  const double wz = SteadyYawRate(NmpcModel(Vehicle(), p.yaw_damping_n_m_s));
  const Vector3d target(0.0, 0.0, 1.0);
  const Vector3d offset = 0.5 * Vector3d(0.6, -0.6, 0.5).normalized();
  const ClosedLoop loop = MakeClosedLoop(p, HoverState(target + offset, wz, 0.4), target);
  Simulator sim(*loop.diagram);
  double max_iterations_seen = 0.0;
  for (int i = 1; i <= 300; ++i) {
    sim.AdvanceTo(0.01 * i);
    const Context& c = loop.diagram->GetSubsystemContext(*loop.nmpc, sim.get_context());
    const Eigen::VectorXd stats = loop.nmpc->get_stats_output_port().Eval(c);
    if (i > 1) max_iterations_seen = std::max(max_iterations_seen, stats[NmpcStats::kIterations]);
  }
  const Context& pc = loop.diagram->GetSubsystemContext(*loop.plant, sim.get_context());
  const State13 x = pc.get_continuous_state_vector();
  const Context& c = loop.diagram->GetSubsystemContext(*loop.nmpc, sim.get_context());
  const Eigen::VectorXd stats = loop.nmpc->get_stats_output_port().Eval(c);
  EXPECT_EQ(stats[NmpcStats::kSolves], 300.0);
  EXPECT_EQ(stats[NmpcStats::kFailures], 0.0);
  EXPECT_LE(max_iterations_seen, 1.0);
  EXPECT_LT((S::Position(x) - target).norm(), 0.02) << "position error after 3 s";
  EXPECT_LT(S::Velocity(x).norm(), 0.05) << "speed after 3 s";
}

TEST(NmpcTest, ValidateNmpcParamsNamesTheField) {
  using M = std::function<void(NmpcParams*)>;
  const std::vector<std::pair<M, std::string>> cases = {
      {[](NmpcParams* p) { p->rate_hz = 0.0; }, "NmpcParams: rate_hz"},
      {[](NmpcParams* p) { p->rate_hz = 0.5; }, "NmpcParams: rate_hz"},  // period > horizon
      {[](NmpcParams* p) { p->horizon_stages = 0; }, "NmpcParams: horizon_stages"},
      {[](NmpcParams* p) { p->stage_dt_s = -0.05; }, "NmpcParams: stage_dt_s"},
      {[](NmpcParams* p) { p->rk4_substeps = 0; }, "NmpcParams: rk4_substeps"},
      {[](NmpcParams* p) { p->q_position[2] = -1.0; }, "NmpcParams: q_position"},
      {[](NmpcParams* p) { p->q_tilt[0] = std::nan(""); }, "NmpcParams: q_tilt"},
      {[](NmpcParams* p) { p->q_velocity[1] = -1.0; }, "NmpcParams: q_velocity"},
      {[](NmpcParams* p) { p->q_tilt_rate[2] = -1.0; }, "NmpcParams: q_tilt_rate"},
      {[](NmpcParams* p) { p->q_thrust[0] = -1.0; }, "NmpcParams: q_thrust"},
      {[](NmpcParams* p) { p->terminal_weight_scale = -1.0; }, "NmpcParams: terminal_weight_scale"},
      {[](NmpcParams* p) { p->yaw_damping_n_m_s = -1.0; }, "NmpcParams: yaw_damping_n_m_s"},
      {[](NmpcParams* p) { p->max_solve_time_s = -1.0; }, "NmpcParams: max_solve_time_s"},
      {[](NmpcParams* p) { p->max_iterations = 0; }, "NmpcParams: max_iterations"},
      {[](NmpcParams* p) { p->tolerance = 0.0; }, "NmpcParams: tolerance"},
  };
  EXPECT_NO_THROW(ValidateNmpcParams(TestParams()));
  for (const auto& [mutate, field] : cases) {
    NmpcParams p = TestParams();
    mutate(&p);
    EXPECT_MESSAGE(ValidateNmpcParams(p), field.c_str());
    EXPECT_THROW(ValidateNmpcParams(p), std::invalid_argument) << field;
    EXPECT_MESSAGE((Nmpc{Vehicle(), p}), field.c_str());  // the constructor validates too
  }
  // The vehicle model is checked by the constructor (vehicle_model.h has the cases).
  vehicle::VehicleModel low = Vehicle();
  low.max_rpm = 5000.0;
  EXPECT_MESSAGE((Nmpc{low, TestParams()}), "VehicleModel: max_rpm must be above the hover speed");
  vehicle::VehicleModel collinear = Vehicle();
  collinear.rotor_xy_m[1] = collinear.rotor_xy_m[0];
  EXPECT_MESSAGE((Nmpc{collinear, TestParams()}), "VehicleModel: rotor_xy_m");
  EXPECT_MESSAGE(CalcYawDampingForSpinRate(Vehicle(), 0.0), "spin rate");
  EXPECT_MESSAGE(CalcYawDampingForSpinRate(Vehicle(), -3.0), "spin rate");
}

}  // namespace
}  // namespace spinner::systems
