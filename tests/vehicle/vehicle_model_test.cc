#include "spinner/vehicle/vehicle_model.h"

#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Geometry>

#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/paper_vehicle_model.h"

namespace spinner::vehicle {
namespace {

using Eigen::Vector2d;
using Eigen::Vector3d;

using ::spinner::testing::PaperVehicleModel;

TEST(VehicleModelTest, Eq5IsTheSumOfTheRotorsForcesAndMoments) {
  const VehicleModel m = PaperVehicleModel();
  const Eigen::Matrix<double, 4, 3> M_t = m.CalcFullAllocationMatrix();
  std::mt19937 gen(3);
  std::uniform_real_distribution<double> thrust(0.0, 8.0);
  for (int trial = 0; trial < 5; ++trial) {
    const Vector3d u(thrust(gen), thrust(gen), thrust(gen));
    // Independently: each rotor's force u_i z_B at its hub, r_i x F_i, and its drag torque.
    double T = 0.0;
    Vector3d tau = Vector3d::Zero();
    for (int i = 0; i < 3; ++i) {
      const Vector3d r(m.rotor_xy_m[i].x(), m.rotor_xy_m[i].y(), 0.0);
      const Vector3d F = u[i] * Vector3d::UnitZ();
      T += u[i];
      tau += r.cross(F) - m.spin[i] * m.torque_coeff_m * u[i] * Vector3d::UnitZ();
    }
    const Eigen::Vector4d Tt = M_t * u;
    EXPECT_NEAR(Tt[0], T, 1e-14);
    EXPECT_LT((Tt.tail<3>() - tau).norm(), 1e-14);
  }
  EXPECT_EQ(m.CalcAllocationMatrix(), M_t.topRows<3>());
  EXPECT_LT((m.CalcAllocationInverse() * m.CalcAllocationMatrix() - Eigen::Matrix3d::Identity())
                .norm(), 1e-14);
}

TEST(VehicleModelTest, TheCollectiveSplitAndTheHoverThrustsHaveTheirClosedForms) {
  const VehicleModel m = PaperVehicleModel();
  // Rotors 1 and 2 mirror each other about x_B, so c_1 = c_2, and the pitch moment
  // x_0 c_0 + 2 x_1 c_1 = 0 with c_0 + 2 c_1 = 1 gives c_0 = -x_1 / (x_0 - x_1).
  const double x0 = 0.125, x1 = -0.063;
  const double c0 = -x1 / (x0 - x1), c1 = 0.5 * (1.0 - c0);
  const Vector3d c = m.CalcCollectiveSplit();
  EXPECT_NEAR(c[0], c0, 1e-15);
  EXPECT_NEAR(c[1], c1, 1e-15);
  EXPECT_NEAR(c[2], c1, 1e-15);
  const Vector3d u = m.CalcHoverThrusts();
  EXPECT_LT((u - m.mass_kg * m.gravity_m_s2 * Vector3d(c0, c1, c1)).norm(), 1e-14);
  EXPECT_NEAR(m.min_rotor_thrust_n(), 0.0, 0.0);
  EXPECT_NEAR(m.max_rotor_thrust_n(), 1.41e-8 * 28000.0 * 28000.0, 1e-12);
}

TEST(VehicleModelTest, RpmForThrustsInvertsTheStaticModelWithinTheLimits) {
  VehicleModel m = PaperVehicleModel();
  m.min_rpm = 1000.0;
  const double k_t = m.thrust_coeff_n_per_rpm2;
  const Vector3d rpm = m.CalcRpmForThrusts(Vector3d(k_t * 15000.0 * 15000.0, -1.0, 1e9));
  EXPECT_NEAR(rpm[0], 15000.0, 1e-9);
  EXPECT_EQ(rpm[1], 1000.0);   // a negative thrust: the lower limit
  EXPECT_EQ(rpm[2], 28000.0);  // beyond the motor: the upper limit
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const Vector3d held = m.CalcRpmForThrusts(Vector3d(nan, std::numeric_limits<double>::infinity(), 0.0));
  EXPECT_EQ(held, Vector3d::Constant(1000.0));  // never NaN
}

TEST(VehicleModelTest, ValidationNamesTheField) {
  EXPECT_NO_THROW(ValidateVehicleModel(PaperVehicleModel()));
  EXPECT_MESSAGE(ValidateVehicleModel(VehicleModel{}), "VehicleModel: mass_kg must be finite and positive, got 0");
  using Edit = std::function<void(VehicleModel*)>;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const std::vector<std::pair<Edit, std::string>> cases = {
      {[](VehicleModel* m) { m->mass_kg = -1.0; }, "mass_kg"},
      {[nan](VehicleModel* m) { m->gravity_m_s2 = nan; }, "gravity_m_s2"},
      {[](VehicleModel* m) { m->inertia_kg_m2[1] = 0.0; }, "inertia_kg_m2"},
      {[](VehicleModel* m) { m->drag_kg_s[2] = -0.1; }, "drag_kg_s"},
      {[nan](VehicleModel* m) { m->rotor_xy_m[1].x() = nan; }, "rotor_xy_m must be finite"},
      {[](VehicleModel* m) { m->spin[0] = 0.5; }, "spin must be +1 or -1"},
      {[](VehicleModel* m) { m->thrust_coeff_n_per_rpm2 = 0.0; }, "thrust_coeff_n_per_rpm2"},
      {[](VehicleModel* m) { m->torque_coeff_m = 0.0; }, "torque_coeff_m"},
      {[](VehicleModel* m) { m->min_rpm = -1.0; }, "min_rpm"},
      {[](VehicleModel* m) { m->min_rpm = m->max_rpm; }, "min_rpm must be below max_rpm"},
      {[](VehicleModel* m) { m->motor_time_constant_s = 0.0; }, "motor_time_constant_s"},
      {[](VehicleModel* m) { m->rotor_xy_m[1] = m->rotor_xy_m[0]; }, "rotor_xy_m must be non-collinear"},
      {[](VehicleModel* m) { m->rotor_xy_m[0] = Vector2d(-0.03, 0.0); }, "rotor_xy_m must be around the centre of mass"},
      {[](VehicleModel* m) { m->max_rpm = 5000.0; }, "max_rpm must be above the hover speed"},
  };
  for (const auto& [edit, expected] : cases) {
    VehicleModel m = PaperVehicleModel();
    edit(&m);
    EXPECT_MESSAGE(ValidateVehicleModel(m), "VehicleModel: ", expected.c_str());
  }
}

TEST(VehicleModelTest, ModelErrorsScaleAndMoveTheCentreOfMass) {
  const VehicleModel nominal = PaperVehicleModel();
  EXPECT_EQ(ApplyModelError(nominal, {}).CalcFullAllocationMatrix(), nominal.CalcFullAllocationMatrix());
  VehicleModelError e;
  e.mass = 1.1;
  e.inertia = 0.8;
  e.drag = 1.5;
  e.thrust_coeff = 0.9;
  e.torque_coeff = 1.2;
  e.motor_time_constant = 2.0;
  e.com_offset_m = Vector3d(0.01, -0.005, 0.02);
  const VehicleModel m = ApplyModelError(nominal, e);
  EXPECT_DOUBLE_EQ(m.mass_kg, 1.1 * 1.15);
  EXPECT_EQ(m.inertia_kg_m2, 0.8 * nominal.inertia_kg_m2);
  EXPECT_EQ(m.drag_kg_s, 1.5 * nominal.drag_kg_s);
  EXPECT_DOUBLE_EQ(m.thrust_coeff_n_per_rpm2, 0.9 * 1.41e-8);
  EXPECT_DOUBLE_EQ(m.torque_coeff_m, 1.2 * 0.015);
  EXPECT_DOUBLE_EQ(m.motor_time_constant_s, 0.06);
  EXPECT_EQ(m.gravity_m_s2, nominal.gravity_m_s2);
  EXPECT_EQ(m.max_rpm, nominal.max_rpm);
  EXPECT_NO_THROW(ValidateVehicleModel(m));
  // The model's torque-free hover puts the resultant thrust through the centre of mass it
  // believes in: sum u_i r_i / sum u_i = the offset, in the true body frame.
  const Vector3d u = m.CalcHoverThrusts();
  Vector2d centre = Vector2d::Zero();
  for (int i = 0; i < 3; ++i) centre += u[i] * nominal.rotor_xy_m[i];
  centre /= u.sum();
  EXPECT_LT((centre - e.com_offset_m.head<2>()).norm(), 1e-15);
}

TEST(VehicleModelTest, ModelErrorsOutsideTheirPhysicalRangesAreNamed) {
  const VehicleModel nominal = PaperVehicleModel();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  using Edit = std::function<void(VehicleModelError*)>;
  const std::vector<std::pair<Edit, std::string>> cases = {
      {[](VehicleModelError* e) { e->mass = 0.49; }, "VehicleModelError: mass must be a finite scale factor in [0.5, 2], got 0.49"},
      {[](VehicleModelError* e) { e->inertia = 2.01; }, "VehicleModelError: inertia"},
      {[nan](VehicleModelError* e) { e->drag = nan; }, "VehicleModelError: drag"},
      {[](VehicleModelError* e) { e->thrust_coeff = 0.0; }, "VehicleModelError: thrust_coeff"},
      {[](VehicleModelError* e) { e->torque_coeff = -1.0; }, "VehicleModelError: torque_coeff"},
      {[](VehicleModelError* e) { e->motor_time_constant = 3.0; }, "VehicleModelError: motor_time_constant"},
      {[nan](VehicleModelError* e) { e->com_offset_m.z() = nan; }, "VehicleModelError: com_offset_m must be finite"},
      {[](VehicleModelError* e) { e->com_offset_m = Vector3d(0.0, 0.0, 0.2); },
       "VehicleModelError: com_offset_m must be shorter than the nearest hub's distance"},
  };
  for (const auto& [edit, expected] : cases) {
    VehicleModelError e;
    edit(&e);
    EXPECT_MESSAGE(ApplyModelError(nominal, e), expected.c_str());
  }
  // Shorter than a hub's distance but 0.1 m sideways, the believed centre of mass is outside
  // the rotor triangle: the model is checked by ValidateVehicleModel, not by ApplyModelError.
  VehicleModelError e;
  e.com_offset_m = Vector3d(0.0, 0.1, 0.0);
  EXPECT_MESSAGE(ValidateVehicleModel(ApplyModelError(nominal, e)), "around the centre of mass");
}

}  // namespace
}  // namespace spinner::vehicle
