#include "spinner/physics/simbody_plant.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <iomanip>
#include <sstream>
#include <random>
#include <string>

#include <Eigen/Cholesky>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/constant.h"
#include "tests/physics/torque_free_body.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::physics {
namespace {

using Eigen::Matrix3d;
using Eigen::Quaterniond;
using Eigen::Vector3d;
using Eigen::VectorXd;
using systems::Context;

double RelErr(const VectorXd& a, const VectorXd& b) {
  return (a - b).norm() / std::max(b.norm(), 1e-300);
}

std::string Sci(double v) {
  std::ostringstream out;
  out << std::scientific << std::setprecision(3) << v;
  return out.str();
}

using ::spinner::testing::MessageOf;

class Random {
 public:
  explicit Random(unsigned seed) : gen_(seed) {}
  double Uniform(double lo, double hi) {
    return std::uniform_real_distribution<double>(lo, hi)(gen_);
  }
  Vector3d Vec(double scale) {
    return Vector3d(Uniform(-scale, scale), Uniform(-scale, scale), Uniform(-scale, scale));
  }
  Quaterniond Rotation() {
    Eigen::Vector4d v(Uniform(-1, 1), Uniform(-1, 1), Uniform(-1, 1), Uniform(-1, 1));
    v.normalize();
    return Quaterniond(v[0], v[1], v[2], v[3]);
  }

 private:
  std::mt19937 gen_;
};

// An asymmetric body with its com off the body origin and a full inertia.
RigidBodySpec RandomBody(Random* rng) {
  RigidBodySpec b;
  b.mass_kg = rng->Uniform(0.5, 2.0);
  b.com_m = rng->Vec(0.05);
  const Matrix3d R0 = rng->Rotation().toRotationMatrix();
  const Vector3d moments(rng->Uniform(4e-3, 7e-3), rng->Uniform(4e-3, 7e-3),
                         rng->Uniform(4e-3, 7e-3));
  b.inertia_kg_m2 = R0 * moments.asDiagonal() * R0.transpose();
  return b;
}

// Independent implementation: Euler's equations about the com, in the body
// frame, and the quaternion kinematics qdot = 1/2 q (x) (0, w_B). State and
// result in the plant's layout [q_WB; p_WBo; w_WB_W; v_WBo_W].
VectorXd EulerDerivatives(const RigidBodySpec& body, const Vector3d& g_W, const VectorXd& x,
                          const Vector3d& f_B, const Vector3d& tau_B) {
  const Quaterniond q(x[0], x[1], x[2], x[3]);
  const Matrix3d R = q.toRotationMatrix();
  const Vector3d w_W = x.segment<3>(7), v_W = x.segment<3>(10);
  const Vector3d w_B = R.transpose() * w_W;
  const Quaterniond qdot = q * Quaterniond(0.0, w_B.x(), w_B.y(), w_B.z());
  const Matrix3d& J = body.inertia_kg_m2;
  const Vector3d wdot_B = J.ldlt().solve(tau_B - w_B.cross(J * w_B));
  const Vector3d alpha_W = R * wdot_B;
  const Vector3d r_W = R * body.com_m;  // Bo -> Bcm
  const Vector3d a_com_W = g_W + R * f_B / body.mass_kg;
  const Vector3d a_Bo_W = a_com_W - alpha_W.cross(r_W) - w_W.cross(w_W.cross(r_W));
  VectorXd xdot(13);
  xdot << 0.5 * qdot.w(), 0.5 * qdot.x(), 0.5 * qdot.y(), 0.5 * qdot.z(), v_W, alpha_W, a_Bo_W;
  return xdot;
}

VectorXd Derivatives(const SimbodyPlant& plant, const Context& context) {
  VectorXd xdot(plant.num_continuous_states());
  systems::ContinuousState d(xdot.data(), plant.num_q(), plant.num_v(), 0);
  plant.CalcTimeDerivatives(context, &d);
  return xdot;
}

TEST(SimbodyPlant, StateLayoutPortsAndDefaults) {
  SimbodyPlant plant(test::VehicleSpec(true));
  EXPECT_EQ(plant.num_q(), 7);
  EXPECT_EQ(plant.num_v(), 6);
  EXPECT_EQ(plant.num_quaternions(), 1);
  EXPECT_TRUE(plant.HasStateProjection());
  EXPECT_EQ(plant.get_force_input_port().get_name(), "body_force");
  EXPECT_EQ(plant.get_torque_input_port().get_name(), "body_torque");
  EXPECT_EQ(plant.get_pose_output_port().get_name(), "pose");
  EXPECT_EQ(plant.get_velocity_output_port().get_name(), "velocity");
  EXPECT_EQ(plant.get_angular_velocity_body_output_port().get_name(), "angular_velocity_body");
  EXPECT_EQ(plant.get_acceleration_output_port().get_name(), "acceleration");
  EXPECT_FALSE(plant.HasDirectFeedthrough(0, plant.get_pose_output_port().get_index()));
  EXPECT_TRUE(plant.HasDirectFeedthrough(0, plant.get_acceleration_output_port().get_index()));
  auto context = plant.CreateDefaultContext();
  VectorXd x0 = VectorXd::Zero(13);
  x0[0] = 1.0;
  EXPECT_EQ(VectorXd(context->get_continuous_state_vector()), x0);
  // At rest under gravity only.
  plant.get_force_input_port().FixValue(context.get(), Vector3d::Zero());
  plant.get_torque_input_port().FixValue(context.get(), Vector3d::Zero());
  VectorXd expected = VectorXd::Zero(13);
  expected[12] = -9.81;
  EXPECT_LT((Derivatives(plant, *context) - expected).norm(), 1e-15);
}

TEST(SimbodyPlant, DerivativesMatchEulerEquations) {
  Random rng(7);
  double worst = 0;
  for (int trial = 0; trial < 20; ++trial) {
    const RigidBodySpec body = RandomBody(&rng);
    const Vector3d g = trial % 2 ? Vector3d(0, 0, -9.81) : Vector3d::Zero();
    MultibodySpec spec;
    spec.AddFreeBody("body", body);
    spec.set_gravity(g);
    SimbodyPlant plant(spec);
    auto context = plant.CreateDefaultContext();
    const Quaterniond q = rng.Rotation();
    plant.SetPose(context.get(), rng.Vec(3.0), q);
    plant.SetVelocity(context.get(), rng.Vec(10.0), rng.Vec(2.0));
    const Vector3d f_B = rng.Vec(5.0), tau_B = rng.Vec(0.05);
    plant.get_force_input_port().FixValue(context.get(), f_B);
    plant.get_torque_input_port().FixValue(context.get(), tau_B);

    const VectorXd x = context->get_continuous_state_vector();
    const VectorXd expected = EulerDerivatives(body, g, x, f_B, tau_B);
    const VectorXd actual = Derivatives(plant, *context);
    // Block by block, relative to each block's size.
    for (auto [start, size] : {std::pair{0, 4}, {4, 3}, {7, 3}, {10, 3}}) {
      const double err = RelErr(actual.segment(start, size), expected.segment(start, size));
      worst = std::max(worst, err);
      EXPECT_LT(err, 1e-12) << "trial " << trial << ", state block at " << start;
    }
  }
  RecordProperty("worst_relative_error", Sci(worst));
}

TEST(SimbodyPlant, OutputsAgreeWithSimbodyKinematics) {
  Random rng(11);
  const RigidBodySpec body = RandomBody(&rng);
  MultibodySpec spec;
  spec.AddFreeBody("body", body);
  SimbodyPlant plant(spec);
  auto context = plant.CreateDefaultContext();
  Quaterniond q = rng.Rotation();
  if (q.w() > 0) q.coeffs() = -q.coeffs();  // the output keeps the state's sign
  plant.SetPose(context.get(), rng.Vec(3.0), q);
  plant.SetVelocity(context.get(), rng.Vec(10.0), rng.Vec(2.0));
  plant.get_force_input_port().FixValue(context.get(), rng.Vec(5.0));
  plant.get_torque_input_port().FixValue(context.get(), rng.Vec(0.05));

  // Direct from q/u (the ports) vs Simbody's realized body kinematics.
  const BodyKinematics k = plant.CalcBodyKinematics(*context, 0);
  const VectorXd pose = plant.get_pose_output_port().Eval(*context);
  const VectorXd vel = plant.get_velocity_output_port().Eval(*context);
  const VectorXd w_B = plant.get_angular_velocity_body_output_port().Eval(*context);
  EXPECT_LT((pose.head<3>() - k.p_WBo_W).norm(), 1e-15);
  EXPECT_LT((Quaterniond(pose[3], pose[4], pose[5], pose[6]).toRotationMatrix() - k.R_WB).norm(),
            1e-15);
  EXPECT_LT((q.toRotationMatrix() - k.R_WB).norm(), 1e-15);
  EXPECT_NEAR(pose[3], q.w(), 1e-15);  // the state's sign is kept
  EXPECT_LT((pose.tail<3>() - q.vec()).norm(), 1e-15);
  EXPECT_LT((vel.head<3>() - k.w_WB_W).norm(), 1e-15);
  EXPECT_LT((vel.tail<3>() - k.v_WBo_W).norm(), 1e-15);
  EXPECT_LT((w_B - k.R_WB.transpose() * k.w_WB_W).norm(), 1e-14);

  // Acceleration: the port, the query and the derivatives' udot agree.
  const VectorXd acc = plant.get_acceleration_output_port().Eval(*context);
  const VectorXd xdot = Derivatives(plant, *context);
  EXPECT_LT((acc - xdot.tail<6>()).norm(), 1e-15);
  EXPECT_LT((acc - VectorXd(plant.CalcBodyAcceleration(*context, 0))).norm(), 1e-15);

  // Simbody's energy and momentum agree with the formulas.
  const Vector3d w_W = k.w_WB_W;
  const Vector3d r_W = k.R_WB * body.com_m;
  const Vector3d v_com = k.v_WBo_W + w_W.cross(r_W);
  const Vector3d wb = k.R_WB.transpose() * w_W;
  const double energy =
      0.5 * wb.dot(body.inertia_kg_m2 * wb) + 0.5 * body.mass_kg * v_com.squaredNorm();
  EXPECT_NEAR(plant.CalcKineticEnergy(*context), energy, 1e-13 * energy);
  const Vector3d h = k.R_WB * body.inertia_kg_m2 * wb +
                     body.mass_kg * (k.p_WBo_W + r_W).cross(v_com);
  const Eigen::Matrix<double, 6, 1> momentum = plant.CalcMomentumWorld(*context);
  EXPECT_LT(RelErr(momentum.head<3>(), h), 1e-13);
  EXPECT_LT(RelErr(momentum.tail<3>(), body.mass_kg * v_com), 1e-13);
}

TEST(SimbodyPlant, AccelerationFollowsInputAndStateChanges) {
  SimbodyPlant plant(test::VehicleSpec(false));
  auto context = test::InitialContext(plant);
  const auto& acc = plant.get_acceleration_output_port();
  EXPECT_LT(VectorXd(acc.Eval(*context)).tail<3>().norm(), 1e-15);
  plant.get_force_input_port().FixValue(context.get(), Vector3d(0, 0, 2.3));
  const Vector3d a = VectorXd(acc.Eval(*context)).tail<3>();
  EXPECT_LT((a - test::kQ0 * Vector3d(0, 0, 2.0)).norm(), 1e-14);  // 2.3 N / 1.15 kg
  plant.SetPose(context.get(), test::kP0, Quaterniond::Identity());
  EXPECT_LT((VectorXd(acc.Eval(*context)).tail<3>() - Vector3d(0, 0, 2.0)).norm(), 1e-14);
}

TEST(SimbodyPlant, ContextsHaveTheirOwnSimbodyState) {
  Random rng(3);
  SimbodyPlant plant(test::VehicleSpec(true));
  auto a = plant.CreateDefaultContext();
  auto b = plant.CreateDefaultContext();
  for (Context* c : {a.get(), b.get()}) {
    plant.SetPose(c, rng.Vec(1.0), rng.Rotation());
    plant.SetVelocity(c, rng.Vec(10.0), rng.Vec(1.0));
    plant.get_force_input_port().FixValue(c, rng.Vec(3.0));
    plant.get_torque_input_port().FixValue(c, rng.Vec(0.01));
  }
  auto fresh = [&](const Context& c) {
    auto f = plant.CreateDefaultContext();
    f->SetContinuousState(c.get_continuous_state_vector());
    plant.get_force_input_port().FixValue(f.get(), plant.get_force_input_port().Eval(c));
    plant.get_torque_input_port().FixValue(f.get(), plant.get_torque_input_port().Eval(c));
    return Derivatives(plant, *f);
  };
  const VectorXd da = fresh(*a), db = fresh(*b);
  ASSERT_GT((da - db).norm(), 1.0);
  for (int i = 0; i < 3; ++i) {  // interleaved evaluations
    EXPECT_EQ(Derivatives(plant, *a), da);
    EXPECT_EQ(VectorXd(plant.get_acceleration_output_port().Eval(*b)), db.tail<6>());
    EXPECT_EQ(Derivatives(plant, *b), db);
    EXPECT_EQ(VectorXd(plant.get_acceleration_output_port().Eval(*a)), da.tail<6>());
  }
}

TEST(SimbodyPlant, ProjectionRenormalizesTheQuaternion) {
  SimbodyPlant plant(test::VehicleSpec(true));
  auto context = test::InitialContext(plant);
  const VectorXd x0 = context->get_continuous_state_vector();
  for (double scale : {1.01, 1.0 + 1e-9, 1.0 - 3e-13}) {
    context->SetContinuousState(x0);
    context->get_mutable_continuous_state().get_mutable_q().head<4>() *= scale;
    EXPECT_NEAR(plant.CalcConstraintError(*context), std::abs(scale - 1.0), 1e-15);
    plant.ProjectState(context.get());
    const VectorXd x = context->get_continuous_state_vector();
    EXPECT_LT(std::abs(1.0 - x.head<4>().norm()), 1e-15) << "scale " << scale;
    EXPECT_LT((x - x0).norm(), 1e-15) << "scale " << scale;  // direction and the rest kept
    EXPECT_LT(plant.CalcConstraintError(*context), 1e-15);
  }
}

TEST(SimbodyPlant, TorqueFreeBodyConservesEnergyAndMomentum) {
  const test::Rk4Run& run = test::TorqueFreeRun();
  EXPECT_LT(run.max_energy_error, 1e-9);
  EXPECT_LT(run.max_momentum_error, 1e-9);
  EXPECT_LT(run.max_error_before_projection, 1e-12);     // one step's drift
  EXPECT_LT(run.max_norm_error_after_projection, 1e-12);
  RecordProperty("energy_rel_error", Sci(run.max_energy_error));
  RecordProperty("momentum_rel_error", Sci(run.max_momentum_error));
  RecordProperty("wall_s", Sci(run.wall_s));
  // The free com moves on a straight line (RK4 is exact for it).
  const Vector3d p = run.x_final.segment<3>(4);
  EXPECT_LT((p - (test::kP0 + 10.0 * test::kV0)).norm(), 1e-11);
}

TEST(SimbodyPlant, SpinningBodyUnderGravity) {
  const test::Rk4Run run = test::RunRk4(true);
  // Uniform gravity exerts no torque about the com.
  EXPECT_LT(run.max_energy_error, 1e-9);
  EXPECT_LT(run.max_momentum_error, 1e-9);
  EXPECT_LT(run.max_norm_error_after_projection, 1e-12);
  const double t = 10.0;
  const Vector3d g(0, 0, -9.81);
  const Vector3d p = test::kP0 + test::kV0 * t + 0.5 * g * t * t;
  EXPECT_LT((run.x_final.segment<3>(4) - p).norm(), 1e-10 * p.norm());
  EXPECT_LT((run.x_final.segment<3>(10) - (test::kV0 + g * t)).norm(), 1e-10 * (g * t).norm());
}

TEST(SimbodyPlant, FreeFallWithConstantBodyForceIsExact) {
  SimbodyPlant plant(test::VehicleSpec(true));
  auto context = plant.CreateDefaultContext();
  const Quaterniond q(Eigen::AngleAxisd(0.7, Vector3d(0.3, -1.0, 0.2).normalized()));
  const Vector3d p0(1, 2, 3), v0(-0.5, 0.25, 2.0), f_B(1.2, -0.4, 8.0);
  plant.SetPose(context.get(), p0, q);
  plant.SetVelocity(context.get(), Vector3d::Zero(), v0);
  plant.get_force_input_port().FixValue(context.get(), f_B);
  plant.get_torque_input_port().FixValue(context.get(), Vector3d::Zero());
  systems::Simulator sim(plant, std::move(context));
  sim.ResetIntegrator<systems::RungeKutta4Integrator>(1e-3);
  sim.AdvanceTo(1.5);
  const Vector3d a = Vector3d(0, 0, -9.81) + q * f_B / 1.15;
  const double t = 1.5;
  const VectorXd x = sim.get_context().get_continuous_state_vector();
  // Exact up to round-off (1500 steps).
  const Vector3d p = p0 + v0 * t + 0.5 * a * t * t, v = v0 + a * t;
  EXPECT_LT((x.segment<3>(4) - p).norm(), 1e-13 * p.norm() * 10);
  EXPECT_LT((x.segment<3>(10) - v).norm(), 1e-13 * v.norm() * 10);
  EXPECT_NEAR(x[0], q.w(), 1e-15);
  EXPECT_LT((x.segment<3>(1) - q.vec()).norm(), 1e-15);
}

TEST(SimbodyPlant, HoversInADiagram) {
  systems::DiagramBuilder builder;
  auto* plant = builder.AddNamedSystem<SimbodyPlant>("plant", test::VehicleSpec(true));
  auto* thrust = builder.AddNamedSystem<systems::Constant>("thrust", Vector3d(0, 0, 1.15 * 9.81));
  auto* torque = builder.AddNamedSystem<systems::Constant>("torque", Vector3d(0, 0, 1e-3));
  builder.Connect(thrust->get_output_port(), plant->get_force_input_port());
  builder.Connect(torque->get_output_port(), plant->get_torque_input_port());
  builder.ExportOutput(plant->get_pose_output_port(), "pose");
  builder.ExportOutput(plant->get_acceleration_output_port(), "acceleration");
  auto diagram = builder.Build();
  EXPECT_TRUE(diagram->HasStateProjection());
  systems::Simulator sim(*diagram);
  Context& plant_context = diagram->GetMutableSubsystemContext(*plant, &sim.get_mutable_context());
  plant->SetPose(&plant_context, Vector3d(0, 0, 1), Quaterniond::Identity());
  sim.ResetIntegrator<systems::RungeKutta4Integrator>(1e-3);
  sim.AdvanceTo(2.0);
  const VectorXd pose = diagram->GetOutputPort("pose").Eval(sim.get_context());
  const VectorXd acc = diagram->GetOutputPort("acceleration").Eval(sim.get_context());
  EXPECT_LT((pose.head<3>() - Vector3d(0, 0, 1)).norm(), 1e-12);  // thrust balances gravity
  const double yaw_rate = 1e-3 / 6.05e-3;                          // rad/s^2
  EXPECT_LT((acc - (VectorXd(6) << 0, 0, yaw_rate, 0, 0, 0).finished()).norm(), 1e-12);
  const double yaw = 0.5 * yaw_rate * 4.0;
  EXPECT_NEAR(pose[6], std::sin(0.5 * yaw), 1e-12);  // q = (cos yaw/2, 0, 0, sin yaw/2)
  sim.get_mutable_context().get_mutable_continuous_state_vector()[0] *= 1.5;
  EXPECT_GT(diagram->CalcConstraintError(sim.get_context()), 0.1);
  diagram->ProjectState(&sim.get_mutable_context());
  EXPECT_LT(diagram->CalcConstraintError(sim.get_context()), 1e-15);
}

TEST(SimbodyPlant, SpecRejectsBadBodies) {
  MultibodySpec spec;
  RigidBodySpec good = test::VehicleBody();
  RigidBodySpec b = good;
  b.mass_kg = -1.0;
  EXPECT_EQ(MessageOf([&] { spec.AddFreeBody("airframe", b); }),
            "MultibodySpec: body 'airframe': mass_kg must be positive and finite, got -1");
  b = good;
  b.inertia_kg_m2(0, 0) = -1e-3;
  EXPECT_NE(MessageOf([&] { spec.AddFreeBody("airframe", b); })
                .find("body 'airframe': inertia_kg_m2 must be positive definite"),
            std::string::npos);
  b = good;
  b.inertia_kg_m2 = Vector3d(1e-3, 1e-3, 5e-3).asDiagonal();
  EXPECT_NE(MessageOf([&] { spec.AddFreeBody("airframe", b); }).find("triangle inequality"),
            std::string::npos);
  b = good;
  b.inertia_kg_m2(0, 1) = 1e-4;
  EXPECT_EQ(MessageOf([&] { spec.AddFreeBody("airframe", b); }),
            "MultibodySpec: body 'airframe': inertia_kg_m2 must be symmetric");
  b = good;
  b.com_m[1] = std::nan("");
  EXPECT_NE(MessageOf([&] { spec.AddFreeBody("airframe", b); }).find("com_m must be finite"),
            std::string::npos);
  EXPECT_EQ(spec.AddFreeBody("airframe", good), 0);
  EXPECT_EQ(MessageOf([&] { spec.AddFreeBody("airframe", good); }),
            "MultibodySpec: body 'airframe' was already added");
  EXPECT_EQ(MessageOf([&] { spec.AddPinBody("rotor", good, 3, Eigen::Isometry3d::Identity()); }),
            "MultibodySpec: pin body 'rotor': parent 3 is not a body index (there are 1 bodies; "
            "-1 is the world)");
  EXPECT_EQ(MessageOf([&] { spec.GetBodyIndex("rotor"); }),
            "MultibodySpec: no body named 'rotor' (bodies: 'airframe')");
  EXPECT_EQ(MessageOf([] { SimbodyPlant plant{MultibodySpec()}; }),
            "SimbodyPlant: the MultibodySpec has no bodies");
  EXPECT_EQ(MessageOf([&] { spec.set_gravity(Vector3d(0, 0, INFINITY)); }),
            "MultibodySpec: gravity must be finite, got (0, 0, inf)");
}

// --- Extension: a rotor on a Pin joint, and a derived plant's loads ---------

RigidBodySpec RotorBody() {
  RigidBodySpec r;
  r.mass_kg = 0.01;
  r.inertia_kg_m2 = Vector3d(2e-6, 2e-6, 4e-6).asDiagonal();
  return r;
}

const Vector3d kHub(0.125, 0.0, 0.02);

MultibodySpec AirframeWithRotor() {
  MultibodySpec spec;
  spec.AddFreeBody("airframe", test::VehicleBody());
  spec.AddPinBody("rotor", RotorBody(), 0, Eigen::Isometry3d(Eigen::Translation3d(kHub)),
                  Eigen::Isometry3d::Identity(), /*ports=*/true);
  spec.set_gravity(Vector3d::Zero());
  return spec;
}

// A derived plant's loads through DoCalcAppliedLoads: motor torque on the pin, thrust at the hub.
class RotorPlant final : public SimbodyPlant {
 public:
  RotorPlant(double motor_torque, const Vector3d& thrust_B)
      : SimbodyPlant(AirframeWithRotor()), motor_torque_(motor_torque), thrust_B_(thrust_B) {}

 private:
  void DoCalcAppliedLoads(const Context& context, const MultibodyKinematics& kinematics,
                          AppliedLoads* loads) const override {
    SimbodyPlant::DoCalcAppliedLoads(context, kinematics, loads);
    loads->mobility[body_v_start(1)] += motor_torque_;  // reacts on the airframe
    loads->AddForceAtPoint(0, kHub, thrust_B_);
  }
  double motor_torque_;
  Vector3d thrust_B_;
};

void FixZeroInputs(const SimbodyPlant& plant, Context* context) {
  for (int i = 0; i < plant.num_input_ports(); ++i) {
    plant.get_input_port(i).FixValue(context, Vector3d::Zero());
  }
}

TEST(SimbodyPlant, PinRotorKinematics) {
  SimbodyPlant plant(AirframeWithRotor());
  EXPECT_EQ(plant.num_q(), 8);
  EXPECT_EQ(plant.num_v(), 7);
  EXPECT_EQ(plant.body_q_start(1), 7);
  EXPECT_EQ(plant.body_v_start(1), 6);
  EXPECT_EQ(plant.get_pose_output_port(1).get_name(), "rotor_pose");
  EXPECT_EQ(plant.get_force_input_port(1).get_name(), "rotor_force");
  auto context = plant.CreateDefaultContext();
  FixZeroInputs(plant, context.get());
  const Quaterniond q_WA(Eigen::AngleAxisd(0.4, Vector3d(1, 1, 0).normalized()));
  const Vector3d p_WA(1, -2, 3), w_WA_W(0.1, 0.2, 3.0);
  plant.SetPose(context.get(), p_WA, q_WA);
  plant.SetVelocity(context.get(), w_WA_W, Vector3d(0.5, 0, 0));
  plant.SetPinAngle(context.get(), 1, 0.3);
  plant.SetPinRate(context.get(), 1, 1500.0);
  const VectorXd pose = plant.get_pose_output_port(1).Eval(*context);
  const Quaterniond q_WR = q_WA * Quaterniond(Eigen::AngleAxisd(0.3, Vector3d::UnitZ()));
  EXPECT_LT((pose.head<3>() - (p_WA + q_WA * kHub)).norm(), 1e-15);
  EXPECT_LT((Quaterniond(pose[3], pose[4], pose[5], pose[6]).toRotationMatrix() -
             q_WR.toRotationMatrix()).norm(), 1e-15);
  const VectorXd w_R = plant.get_angular_velocity_body_output_port(1).Eval(*context);
  const Vector3d expected_w_R = q_WR.conjugate() * (w_WA_W + q_WA * Vector3d(0, 0, 1500.0));
  EXPECT_LT((w_R - expected_w_R).norm(), 1e-12);
  EXPECT_THROW(plant.SetPose(context.get(), p_WA, q_WA, 1), std::invalid_argument);
  EXPECT_THROW(plant.SetPinAngle(context.get(), 0, 0.1), std::invalid_argument);
}

TEST(SimbodyPlant, DerivedPlantLoadsAndMomentum) {
  const Vector3d thrust_B(0.0, 0.1, 3.0);
  RotorPlant plant(0.002, thrust_B);
  auto context = plant.CreateDefaultContext();
  FixZeroInputs(plant, context.get());
  const Quaterniond q_WA(Eigen::AngleAxisd(0.4, Vector3d(1, 1, 0).normalized()));
  plant.SetPose(context.get(), Vector3d(0, 0, 1), q_WA);
  plant.SetVelocity(context.get(), q_WA * Vector3d(0.1, -0.2, 9.3), Vector3d::Zero());
  plant.SetPinRate(context.get(), 1, 1000.0);
  // Newton: total mass times com acceleration is the external force.
  const Eigen::Matrix<double, 6, 1> a0 = plant.CalcBodyAcceleration(*context, 0);
  const Eigen::Matrix<double, 6, 1> a1 = plant.CalcBodyAcceleration(*context, 1);
  const Vector3d net = 1.15 * a0.tail<3>() + 0.01 * a1.tail<3>();
  EXPECT_LT((net - q_WA * thrust_B).norm(), 1e-12);

  // Without thrust the motor torque is internal: momentum is conserved while
  // the rotor spins up.
  RotorPlant internal(0.002, Vector3d::Zero());
  auto c = internal.CreateDefaultContext();
  c->SetContinuousState(context->get_continuous_state_vector());
  FixZeroInputs(internal, c.get());
  const Eigen::Matrix<double, 6, 1> h0 = internal.CalcMomentumWorld(*c);
  const double rate0 = c->get_continuous_state().get_v()[6];
  systems::Simulator sim(internal, std::move(c));
  sim.ResetIntegrator<systems::RungeKutta4Integrator>(1e-4);
  sim.AdvanceTo(0.2);
  const Eigen::Matrix<double, 6, 1> h1 = internal.CalcMomentumWorld(sim.get_context());
  EXPECT_LT((h1 - h0).norm() / h0.norm(), 1e-10);
  EXPECT_GT(sim.get_context().get_continuous_state().get_v()[6], rate0 + 50.0);
}

}  // namespace
}  // namespace spinner::physics
