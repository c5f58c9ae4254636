// PlatformToBody: the body's state from a de-spun platform's against a direct computation (the
// platform's state built from the body's by R_BP = R_z(-psi), w_P = R_z(psi) (w_B - psi' e_z)),
// through its ports, and chained behind a DespunPlatform on a spinning, tilted, moving body.
#include "spinner/systems/estimators/platform_to_body.h"

#include <gtest/gtest.h>

#include <cmath>

#include <Eigen/Geometry>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "spinner/systems/sensors/despun_platform.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::systems::estimators {
namespace {

using vehicle::BodyState;

BodyState SomeBody() {
  BodyState b;
  b.p_W = Eigen::Vector3d(1.0, -2.0, 1.5);
  b.q_WB = Eigen::Quaterniond(Eigen::AngleAxisd(2.3, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(0.1, Eigen::Vector3d(1.0, 2.0, 0.0).normalized()));
  b.v_W = Eigen::Vector3d(0.3, 0.1, -0.2);
  b.w_B = Eigen::Vector3d(0.4, -0.25, 9.3);
  return b;
}

// P's state for B's: p and v the same, R_WP = R_WB R_z(-psi), w_P = R_BP^T (w_B - psi' e_z).
BodyState PlatformOf(const BodyState& b, double psi, double psi_dot) {
  BodyState p = b;
  p.q_WB = b.q_WB * Eigen::Quaterniond(Eigen::AngleAxisd(-psi, Eigen::Vector3d::UnitZ()));
  p.w_B = Eigen::AngleAxisd(psi, Eigen::Vector3d::UnitZ()) * (b.w_B - psi_dot * Eigen::Vector3d::UnitZ());
  return p;
}

void ExpectSameBody(const Eigen::VectorXd& x, const BodyState& b, double tol) {
  const BodyState got = BodyState::FromVector(x);
  EXPECT_LT((got.p_W - b.p_W).norm(), tol);
  EXPECT_LT(got.q_WB.normalized().angularDistance(b.q_WB), tol);
  EXPECT_LT((got.v_W - b.v_W).norm(), tol);
  EXPECT_LT((got.w_B - b.w_B).norm(), tol) << got.w_B.transpose() << " | " << b.w_B.transpose();
}

TEST(PlatformToBodyTest, InvertsThePlatformsKinematics) {
  const BodyState b = SomeBody();
  // psi' = w_B,z: P does not turn about z; psi' off it: P's own yaw rate w_P,z = w_B,z - psi'.
  for (const double psi : {0.0, 0.7, -2.9, 123.4}) {
    for (const double psi_dot : {9.3, 9.25}) {
      SCOPED_TRACE(psi);
      ExpectSameBody(PlatformToBody::Convert(PlatformOf(b, psi, psi_dot).ToVector(), psi, psi_dot), b, 1e-12);
    }
  }
  // psi = 0 (the start): P is B but for the spin.
  const Eigen::VectorXd x_P = PlatformOf(b, 0.0, b.w_B.z()).ToVector();
  EXPECT_LT((BodyState::Attitude(x_P).coeffs() - b.q_WB.coeffs()).norm(), 1e-15);
  EXPECT_NEAR(BodyState::AngularVelocity(x_P).z(), 0.0, 1e-15);
  EXPECT_THROW(PlatformToBody::Convert(Eigen::VectorXd::Zero(12), 0.0, 0.0), std::invalid_argument);
}

TEST(PlatformToBodyTest, ThroughItsPorts) {
  const BodyState b = SomeBody();
  const double psi = 1.1, psi_dot = 9.3;
  DiagramBuilder builder;
  auto* state =
      builder.AddNamedSystem<Constant>("platform_state", Eigen::VectorXd(PlatformOf(b, psi, psi_dot).ToVector()));
  auto* encoder = builder.AddNamedSystem<Constant>("encoder", Eigen::VectorXd(Eigen::Vector2d(psi, psi_dot)));
  auto* to_body = builder.AddNamedSystem<PlatformToBody>("to_body");
  builder.Connect(state->get_output_port(0), to_body->get_platform_state_input_port());
  builder.Connect(encoder->get_output_port(0), to_body->get_encoder_input_port());
  auto diagram = builder.Build();
  auto context = diagram->CreateDefaultContext();
  ExpectSameBody(to_body->get_state_output_port().Eval(diagram->GetSubsystemContext(*to_body, *context)), b, 1e-12);
  EXPECT_TRUE(to_body->HasDirectFeedthrough(0, 0));
  EXPECT_TRUE(to_body->HasDirectFeedthrough(1, 0));
}

TEST(PlatformToBodyTest, RecoversTheBodyBehindADespunPlatform) {
  // P's true state from a DespunPlatform's outputs (w_P = R_WP^T w_WP_W) and its encoder give
  // back the body's true state.
  PrescribedSpinParams bp;
  bp.p0_m = Eigen::Vector3d(0.5, 0.2, 1.0);
  bp.v0_m_s = Eigen::Vector3d(0.4, -0.1, 0.05);
  bp.yaw_rate_rad_s = 9.3;
  bp.roll_rad = 0.05;
  bp.pitch_rad = -0.03;
  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<PrescribedSpin>("body", bp);
  auto* platform = builder.AddNamedSystem<DespunPlatform>("platform");
  builder.Connect(body->get_pose_output_port(), platform->get_pose_input_port());
  builder.Connect(body->get_velocity_output_port(), platform->get_velocity_input_port());
  builder.Connect(body->get_acceleration_output_port(), platform->get_acceleration_input_port());
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  sim.AdvanceTo(0.37);
  const Context& pc = diagram->GetSubsystemContext(*platform, sim.get_context());
  const Context& bc = diagram->GetSubsystemContext(*body, sim.get_context());
  const auto state_of = [](const Eigen::VectorXd& pose, const Eigen::VectorXd& velocity) {
    BodyState s;
    s.p_W = pose.head<3>();
    s.q_WB = Eigen::Quaterniond(pose[3], pose[4], pose[5], pose[6]);
    s.v_W = velocity.tail<3>();
    s.w_B = s.q_WB.conjugate() * velocity.head<3>();
    return s;
  };
  const BodyState x_P =
      state_of(platform->get_pose_output_port().Eval(pc), platform->get_velocity_output_port().Eval(pc));
  const BodyState x_B = state_of(body->get_pose_output_port().Eval(bc), body->get_velocity_output_port().Eval(bc));
  const Eigen::VectorXd& encoder = platform->get_encoder_output_port().Eval(pc);
  EXPECT_GT(std::abs(encoder[0]), 3.0);  // the body has turned well away from P
  ExpectSameBody(PlatformToBody::Convert(x_P.ToVector(), encoder[0], encoder[1]), x_B, 1e-12);
}

}  // namespace
}  // namespace spinner::systems::estimators
