// The Simbody hook of MultibodySpec: what physics/*.cc code (the vehicle)
// uses to add Simbody force elements and constraints. This TU includes
// Simbody (compiled without NDEBUG, see physics/CMakeLists.txt).
#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "spinner/physics/simbody_plant.h"
#include "spinner/physics/simbody_plant_internal.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::physics {
namespace {

using Eigen::VectorXd;

using ::spinner::testing::MessageOf;

RigidBodySpec RotorBody() {
  RigidBodySpec r;
  r.mass_kg = 0.01;
  r.inertia_kg_m2 = Eigen::Vector3d(2e-6, 2e-6, 4e-6).asDiagonal();
  return r;
}

VectorXd Derivatives(const SimbodyPlant& plant, const systems::Context& context) {
  VectorXd xdot(plant.num_continuous_states());
  systems::ContinuousState d(xdot.data(), plant.num_q(), plant.num_v(), 0);
  plant.CalcTimeDerivatives(context, &d);
  return xdot;
}

TEST(SimbodyHook, HooksAddForceElementsAndConstraints) {
  const double c = 3e-6, speed = 5.0;
  MultibodySpec spec;
  const int wheel = spec.AddPinBody("wheel", RotorBody(), -1, Eigen::Isometry3d::Identity());
  const int spun = spec.AddPinBody("spun", RotorBody(), -1,
                                   Eigen::Isometry3d(Eigen::Translation3d(1, 0, 0)));
  spec.AddSimbodyHook([=](internal::SimbodyModel* m) {
    SimTK::Force::MobilityLinearDamper(m->forces, m->bodies[wheel], SimTK::MobilizerUIndex(0), c);
    SimTK::Constraint::ConstantSpeed(m->bodies[spun], speed);
  });
  SimbodyPlant plant(spec);
  EXPECT_EQ(plant.num_quaternions(), 0);
  EXPECT_TRUE(plant.HasStateProjection());
  auto context = plant.CreateDefaultContext();
  plant.SetPinRate(context.get(), wheel, 100.0);
  plant.SetPinRate(context.get(), spun, speed + 0.25);
  EXPECT_NEAR(plant.CalcConstraintError(*context), 0.25, 1e-12);
  plant.ProjectState(context.get());
  EXPECT_NEAR(context->get_continuous_state().get_v()[plant.body_v_start(spun)], speed, 1e-10);
  EXPECT_LT(plant.CalcConstraintError(*context), 1e-10);
  const VectorXd xdot = Derivatives(plant, *context);
  EXPECT_NEAR(xdot[plant.num_q() + plant.body_v_start(wheel)], -c * 100.0 / 4e-6, 1e-9);
  EXPECT_NEAR(xdot[plant.num_q() + plant.body_v_start(spun)], 0.0, 1e-12);

  MultibodySpec bad = spec;
  bad.AddSimbodyHook([](internal::SimbodyModel* m) {
    SimTK::MobilizedBody::Pin(m->matter.Ground(), SimTK::Transform(),
                              SimTK::Body::Rigid(SimTK::MassProperties(1, SimTK::Vec3(0),
                                                                       SimTK::Inertia(1))),
                              SimTK::Transform());
  });
  EXPECT_EQ(MessageOf([&] { SimbodyPlant p{bad}; }),
            "MultibodySpec: a Simbody hook added bodies; add them with AddFreeBody/AddPinBody");
}

}  // namespace
}  // namespace spinner::physics
