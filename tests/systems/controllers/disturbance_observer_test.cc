#include "spinner/systems/controllers/disturbance_observer.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <Eigen/Geometry>

#include "spinner/systems/framework/state.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/paper_vehicle_model.h"

namespace spinner::systems {
namespace {

using Eigen::Vector3d;
using ::spinner::testing::MessageOf;
using ::spinner::testing::PaperVehicleModel;

Eigen::VectorXd State(const Eigen::Quaterniond& q, const Vector3d& v) {
  vehicle::BodyState s;
  s.q_WB = q;
  s.v_W = v;
  return s.ToVector();
}

// The accelerometer of a vehicle that obeys Eq. 2 plus an extra acceleration `extra` (W).
Vector3d SpecificForce(const vehicle::VehicleModel& p, const Eigen::Quaterniond& q,
                       const Vector3d& v, const Vector3d& rpm, const Vector3d& extra) {
  const Eigen::Matrix3d r = q.toRotationMatrix();
  const double thrust = p.thrust_coeff_n_per_rpm2 * rpm.squaredNorm();
  const Vector3d a = (thrust * r.col(2) - r * p.drag_kg_s.cwiseProduct(r.transpose() * v)) / p.mass_kg +
                     Vector3d(0, 0, -9.81) + extra;
  return r.transpose() * (a - Vector3d(0, 0, -9.81));
}

void Step(const DisturbanceObserver& o, Context* c) {
  DiscreteValues next = c->get_discrete_state();
  o.periodic_events().at(0).discrete(*c, &next);
  c->get_mutable_discrete_state().get_mutable_vector(0) = next.get_vector(0);
}

TEST(DisturbanceObserverTest, ModelledMotionHasNoDisturbance) {
  const vehicle::VehicleModel m = PaperVehicleModel();
  const DisturbanceObserver o(m);
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.3, Vector3d(1, 2, 0.5).normalized()));
  const Vector3d v(1.5, -0.7, 0.2), rpm(15000, 16500, 17000);
  const Vector3d d = o.CalcRawDisturbance(State(q, v), SpecificForce(m, q, v, rpm, Vector3d::Zero()), rpm);
  EXPECT_LT(d.norm(), 1e-12);
}

TEST(DisturbanceObserverTest, AConstantPushIsFoundWithTheFiltersTimeConstant) {
  const vehicle::VehicleModel m = PaperVehicleModel();
  DisturbanceObserverParams p;
  const DisturbanceObserver o(m, p);
  auto context = o.CreateDefaultContext();
  const Eigen::Quaterniond q(Eigen::AngleAxisd(0.2, Vector3d::UnitY()));
  const Vector3d v(0.4, 0.1, 0.0), rpm(16000, 16200, 16300), push(1.2, -0.4, 0.3);
  o.get_state_input_port().FixValue(context.get(), State(q, v));
  o.get_specific_force_input_port().FixValue(context.get(), SpecificForce(m, q, v, rpm, push));
  o.get_rpm_meas_input_port().FixValue(context.get(), rpm);
  const int n = 200;  // 1 s at 200 Hz
  for (int k = 0; k < n; ++k) Step(o, context.get());
  const double alpha = 1.0 - std::exp(-2.0 * M_PI * p.cutoff_hz / p.rate_hz);
  const Vector3d expected = push * (1.0 - std::pow(1.0 - alpha, n));
  const Eigen::VectorXd d = o.get_disturbance_output_port().Eval(*context);
  EXPECT_LT((d - expected).norm(), 1e-12);
  for (int k = 0; k < 2000; ++k) Step(o, context.get());
  EXPECT_LT((o.get_disturbance_output_port().Eval(*context) - push).norm(), 1e-9);
}

TEST(DisturbanceObserverTest, NonFiniteInputIsHeldAndCountedAndTheLimitHolds) {
  const vehicle::VehicleModel m = PaperVehicleModel();
  DisturbanceObserverParams p;
  p.max_accel_m_s2 = 2.0;
  const DisturbanceObserver o(m, p);
  auto context = o.CreateDefaultContext();
  const Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  const Vector3d rpm(16000, 16000, 16000);
  o.get_state_input_port().FixValue(context.get(), State(q, Vector3d::Zero()));
  o.get_specific_force_input_port().FixValue(context.get(),
                                             SpecificForce(m, q, Vector3d::Zero(), rpm, Vector3d(50, 0, 0)));
  o.get_rpm_meas_input_port().FixValue(context.get(), rpm);
  for (int k = 0; k < 3000; ++k) Step(o, context.get());
  EXPECT_NEAR(o.get_disturbance_output_port().Eval(*context).norm(), 2.0, 1e-12);
  const Eigen::VectorXd held = o.get_disturbance_output_port().Eval(*context);
  o.get_rpm_meas_input_port().FixValue(context.get(), Vector3d(NAN, 0, 0));
  Step(o, context.get());
  EXPECT_EQ(o.get_disturbance_output_port().Eval(*context), held);
  const Eigen::VectorXd status = o.get_status_output_port().Eval(*context);
  EXPECT_EQ(status[0], 3001);
  EXPECT_EQ(status[1], 1);
}

TEST(DisturbanceObserverTest, BadParamsAreNamed) {
  const vehicle::VehicleModel m = PaperVehicleModel();
  DisturbanceObserverParams p;
  p.cutoff_hz = 150.0;
  EXPECT_NE(MessageOf([&] { DisturbanceObserver o(m, p); }).find("DisturbanceObserverParams: cutoff_hz"),
            std::string::npos);
  vehicle::VehicleModel bad = m;
  bad.mass_kg = -1;
  EXPECT_NE(MessageOf([&] { DisturbanceObserver o(bad); }).find("VehicleModel: mass_kg"), std::string::npos);
  bad = m;
  bad.drag_kg_s.x() = NAN;
  EXPECT_NE(MessageOf([&] { DisturbanceObserver o(bad); }).find("VehicleModel: drag_kg_s"), std::string::npos);
}

}  // namespace
}  // namespace spinner::systems
