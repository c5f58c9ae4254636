// DespunPlatform: its outputs against finite differences of its own pose output on a tumbling,
// spinning, accelerating body (w_WP from d/dt R_WP, alpha_WP from d/dt w_WP, psi' = w_B,z, P's
// origin B's), the same in P as the header writes it, and P's world yaw on a spinning body.
#include "spinner/systems/sensors/despun_platform.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include <Eigen/Geometry>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/integrator_factory.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/framework/leaf_system.h"
#include "spinner/systems/primitives/prescribed_spin.h"

namespace spinner::systems {
namespace {

Eigen::Vector3d Vee(const Eigen::Matrix3d& S) {
  return Eigen::Vector3d(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)) / 2.0;
}

Eigen::Matrix3d Rotation(const Eigen::VectorXd& pose) {
  return Eigen::Quaterniond(pose[3], pose[4], pose[5], pose[6]).normalized().toRotationMatrix();
}

// A body on an analytic path with SimbodyPlant's port layout: R_WB = Rz(a) Ry(b) Rx(c) with a
// spin a = 10 t + 0.3 sin 2t and a wobbling tilt, p = (sin t, 0.5 t, 0.2 t^2). With
// u1 = e_z, u2 = Rz(a) e_y, u3 = Rz(a) Ry(b) e_x: w = a' u1 + b' u2 + c' u3 and
// alpha = a'' u1 + b'' u2 + b' (a' u1 x u2) + c'' u3 + c' ((a' u1 + b' u2) x u3).
class TumblingBody final : public LeafSystem {
 public:
  TumblingBody() {
    DeclareVectorOutputPort("pose", 7, &TumblingBody::CalcPose, OutputDependence::kStateOnly);
    DeclareVectorOutputPort("velocity", 6, &TumblingBody::CalcVelocity, OutputDependence::kStateOnly);
    DeclareVectorOutputPort("acceleration", 6, &TumblingBody::CalcAcceleration, OutputDependence::kStateOnly);
  }
  static Eigen::Vector3d Angles(double t, int derivative) {
    switch (derivative) {
      case 0: return {10.0 * t + 0.3 * std::sin(2 * t), 0.05 + 0.1 * std::sin(3 * t), -0.04 + 0.08 * std::cos(2.5 * t)};
      case 1: return {10.0 + 0.6 * std::cos(2 * t), 0.3 * std::cos(3 * t), -0.2 * std::sin(2.5 * t)};
      default: return {-1.2 * std::sin(2 * t), -0.9 * std::sin(3 * t), -0.5 * std::cos(2.5 * t)};
    }
  }
  static Eigen::Matrix3d R(double t) {
    const Eigen::Vector3d e = Angles(t, 0);
    return (Eigen::AngleAxisd(e[0], Eigen::Vector3d::UnitZ()) * Eigen::AngleAxisd(e[1], Eigen::Vector3d::UnitY()) *
            Eigen::AngleAxisd(e[2], Eigen::Vector3d::UnitX()))
        .toRotationMatrix();
  }

 private:
  void CalcPose(const Context& c, Eigen::VectorXd* y) const {
    const double t = c.get_time();
    const Eigen::Quaterniond q(R(t));
    y->resize(7);
    *y << std::sin(t), 0.5 * t, 0.2 * t * t, q.w(), q.x(), q.y(), q.z();
  }
  static void Axes(double t, Eigen::Vector3d* u1, Eigen::Vector3d* u2, Eigen::Vector3d* u3) {
    const Eigen::Vector3d e = Angles(t, 0);
    const Eigen::AngleAxisd Rz(e[0], Eigen::Vector3d::UnitZ());
    *u1 = Eigen::Vector3d::UnitZ();
    *u2 = Rz * Eigen::Vector3d::UnitY();
    *u3 = Rz * (Eigen::AngleAxisd(e[1], Eigen::Vector3d::UnitY()) * Eigen::Vector3d::UnitX());
  }
  void CalcVelocity(const Context& c, Eigen::VectorXd* y) const {
    const double t = c.get_time();
    Eigen::Vector3d u1, u2, u3;
    Axes(t, &u1, &u2, &u3);
    const Eigen::Vector3d d = Angles(t, 1);
    y->resize(6);
    *y << d[0] * u1 + d[1] * u2 + d[2] * u3, std::cos(t), 0.5, 0.4 * t;
  }
  void CalcAcceleration(const Context& c, Eigen::VectorXd* y) const {
    const double t = c.get_time();
    Eigen::Vector3d u1, u2, u3;
    Axes(t, &u1, &u2, &u3);
    const Eigen::Vector3d d = Angles(t, 1), dd = Angles(t, 2);
    const Eigen::Vector3d alpha = dd[0] * u1 + dd[1] * u2 + d[1] * (d[0] * u1).cross(u2) + dd[2] * u3 +
                                  d[2] * (d[0] * u1 + d[1] * u2).cross(u3);
    y->resize(6);
    *y << alpha, -std::sin(t), 0.0, 0.4;
  }
};

struct Sample {
  Eigen::VectorXd body_pose, body_velocity, body_acceleration, pose, velocity, acceleration, encoder;
};

TEST(DespunPlatformTest, KinematicsMatchFiniteDifferencesOfItsPose) {
  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<TumblingBody>("body");
  auto* platform = builder.AddNamedSystem<DespunPlatform>("platform");
  builder.Connect(body->get_output_port(0), platform->get_pose_input_port());
  builder.Connect(body->get_output_port(1), platform->get_velocity_input_port());
  builder.Connect(body->get_output_port(2), platform->get_acceleration_input_port());
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  IntegratorConfig config;
  config.step = 1e-4;
  sim.set_integrator(MakeIntegrator("rk4", config));
  sim.Initialize();
  const double h = 1e-4;
  const auto sample = [&](double t) {
    sim.AdvanceTo(t);
    const Context& b = diagram->GetSubsystemContext(*body, sim.get_context());
    const Context& c = diagram->GetSubsystemContext(*platform, sim.get_context());
    return Sample{body->get_output_port(0).Eval(b),
                  body->get_output_port(1).Eval(b),
                  body->get_output_port(2).Eval(b),
                  platform->get_pose_output_port().Eval(c),
                  platform->get_velocity_output_port().Eval(c),
                  platform->get_acceleration_output_port().Eval(c),
                  platform->get_encoder_output_port().Eval(c)};
  };
  for (const double t0 : {0.35, 0.9}) {
    SCOPED_TRACE(t0);
    const Sample m = sample(t0 - h), s = sample(t0), p = sample(t0 + h);
    // The test's body is consistent: its w and alpha are the derivatives of its own pose.
    const Eigen::Vector3d w_body_fd = Vee((Rotation(p.body_pose) - Rotation(m.body_pose)) / (2 * h) *
                                          Rotation(s.body_pose).transpose());
    ASSERT_LT((w_body_fd - s.body_velocity.head<3>()).norm(), 2e-5);
    ASSERT_LT(((p.body_velocity.head<3>() - m.body_velocity.head<3>()) / (2 * h) - s.body_acceleration.head<3>())
                  .norm(),
              2e-5);
    // psi' is the body's rate about its own z axis.
    const Eigen::Matrix3d R_WB = Rotation(s.body_pose);
    const Eigen::Vector3d w_B = R_WB.transpose() * s.body_velocity.head<3>();
    EXPECT_NEAR((p.encoder[0] - m.encoder[0]) / (2 * h), w_B.z(), 1e-6);
    EXPECT_NEAR(s.encoder[1], w_B.z(), 1e-12);
    // R_WP = R_WB R_z(-psi); w_WP from d/dt R_WP, alpha_WP from d/dt w_WP.
    const double psi = s.encoder[0];
    EXPECT_LT((Rotation(s.pose) - R_WB * Eigen::AngleAxisd(-psi, Eigen::Vector3d::UnitZ()).toRotationMatrix())
                  .norm(),
              1e-12);
    const Eigen::Vector3d w_fd = Vee((Rotation(p.pose) - Rotation(m.pose)) / (2 * h) * Rotation(s.pose).transpose());
    EXPECT_LT((w_fd - s.velocity.head<3>()).norm(), 2e-5)
        << w_fd.transpose() << " | " << s.velocity.head<3>().transpose();
    const Eigen::Vector3d alpha_fd = (p.velocity.head<3>() - m.velocity.head<3>()) / (2 * h);
    EXPECT_LT((alpha_fd - s.acceleration.head<3>()).norm(), 2e-5)
        << alpha_fd.transpose() << " | " << s.acceleration.head<3>().transpose();
    // P does not share the spin: its rate is the tilt rates and the spin axis's own tilt (z_B off z_W).
    EXPECT_GT(w_B.z(), 9.0);
    EXPECT_LT(s.velocity.head<3>().norm(), 2.5);  // the tilt rates and the spin about a tilted axis: 1.6
    // In P, as the header writes them: w_P = R_z(psi) (w_x, w_y, 0), alpha_P = R_z(psi) ((alpha_x,
    // alpha_y, 0) + w_z e_z x (w_x, w_y, 0)).
    const Eigen::Matrix3d R_WP = Rotation(s.pose);
    const Eigen::AngleAxisd Rz_psi(psi, Eigen::Vector3d::UnitZ());
    const Eigen::Vector3d w_xy(w_B.x(), w_B.y(), 0.0);
    const Eigen::Vector3d alpha_B = R_WB.transpose() * s.body_acceleration.head<3>();
    EXPECT_LT((R_WP.transpose() * s.velocity.head<3>() - Rz_psi * w_xy).norm(), 1e-12);
    const Eigen::Vector3d alpha_P =
        Rz_psi * (Eigen::Vector3d(alpha_B.x(), alpha_B.y(), 0.0) + w_B.z() * Eigen::Vector3d::UnitZ().cross(w_xy));
    EXPECT_LT((R_WP.transpose() * s.acceleration.head<3>() - alpha_P).norm(), 1e-10);
    // P's origin is B's: position, velocity and acceleration pass unchanged.
    EXPECT_EQ(s.pose.head<3>(), s.body_pose.head<3>());
    EXPECT_EQ(s.velocity.tail<3>(), s.body_velocity.tail<3>());
    EXPECT_EQ(s.acceleration.tail<3>(), s.body_acceleration.tail<3>());
  }
}

TEST(DespunPlatformTest, HoldsItsWorldYawWhileTheBodySpins) {
  // A body spinning at 10 rad/s about the vertical with a 1.3 deg tilt fixed in the body: its z
  // axis cones about the vertical. P follows z without spinning about it, so its yaw drifts by
  // the cone's solid angle per turn only: R_WP(2 pi / r) = R_WP(0) R_z(2 pi (1 - cos theta)), a
  // mean drift rate r (1 - cos theta) = 2.6e-3 rad/s, plus a wobble at the spin rate.
  PrescribedSpinParams bp;
  bp.yaw_rate_rad_s = 10.0;
  bp.roll_rad = 0.02;
  bp.pitch_rad = 0.012;
  DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<PrescribedSpin>("body", bp);
  auto* platform = builder.AddNamedSystem<DespunPlatform>("platform");
  builder.Connect(body->get_pose_output_port(), platform->get_pose_input_port());
  builder.Connect(body->get_velocity_output_port(), platform->get_velocity_input_port());
  builder.Connect(body->get_acceleration_output_port(), platform->get_acceleration_input_port());
  auto diagram = builder.Build();
  Simulator sim(*diagram);
  IntegratorConfig config;
  config.step = 1e-3;
  sim.set_integrator(MakeIntegrator("rk4", config));
  sim.Initialize();
  const auto yaw_of_x = [&] {
    const Eigen::VectorXd& pose =
        platform->get_pose_output_port().Eval(diagram->GetSubsystemContext(*platform, sim.get_context()));
    const Eigen::Vector3d x = Rotation(pose).col(0);
    return std::atan2(x.y(), x.x());
  };
  const double yaw0 = yaw_of_x();
  double worst = 0.0;
  for (double t = 0.01; t <= 5.0 + 1e-9; t += 0.01) {
    sim.AdvanceTo(t);
    worst = std::max(worst, std::abs(yaw_of_x() - yaw0));
  }
  const double theta = std::acos(std::cos(bp.roll_rad) * std::cos(bp.pitch_rad));
  const double predicted = bp.yaw_rate_rad_s * (1.0 - std::cos(theta)) * 5.0;
  const double psi = platform->angle(diagram->GetSubsystemContext(*platform, sim.get_context()));
  std::printf("platform yaw: worst %.4f deg over 5 s (cone drift %.4f deg), body turned %.1f rad\n",
              worst * 180.0 / M_PI, predicted * 180.0 / M_PI, psi);
  EXPECT_LT(worst, 2.0 * M_PI / 180.0);  // measured 0.776 deg (the cone's drift: 0.779 deg)
  // Over whole turns the drift is the cone's (a yaw of 50 rad = 7.96 turns: near the end of one).
  EXPECT_NEAR(psi, 50.0 * std::cos(theta), 1e-6);
  const Eigen::Vector3d x_end =
      Rotation(platform->get_pose_output_port().Eval(diagram->GetSubsystemContext(*platform, sim.get_context())))
          .col(0);
  EXPECT_LT(std::abs(std::atan2(x_end.y(), x_end.x()) - yaw0), 2.0 * predicted + 2.0 * theta * theta);
}

TEST(DespunPlatformTest, SetAngleChecksItsValue) {
  DespunPlatform platform;
  auto context = platform.CreateDefaultContext();
  EXPECT_EQ(platform.angle(*context), 0.0);
  platform.set_angle(context.get(), 1.5);
  EXPECT_EQ(platform.angle(*context), 1.5);
  EXPECT_THROW(platform.set_angle(context.get(), std::nan("")), std::invalid_argument);
}

}  // namespace
}  // namespace spinner::systems
