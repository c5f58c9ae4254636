// Differential flatness: hover, Eq. 2 with the yaw-averaged drag, the thrust axis's rate and
// the body rates against finite differences, the yaw-free attitude, free fall and inversion.
#include "spinner/systems/planning/flatness.h"

#include <cmath>
#include <limits>

#include <gtest/gtest.h>

#include "spinner/systems/planning/lemniscate.h"
#include "tests/test_utilities/paper_vehicle_model.h"

namespace spinner::systems::planning {
namespace {

using ::spinner::testing::PaperVehicleModel;

bool AllFinite(const ReferencePoint& r) {
  return r.position.allFinite() && r.velocity.allFinite() && r.acceleration.allFinite() &&
         r.attitude.coeffs().allFinite() && r.thrust_axis.allFinite() && r.thrust_axis_rate.allFinite() &&
         r.body_rates.allFinite() && std::isfinite(r.collective_thrust_n) && std::isfinite(r.time_s);
}

TEST(FlatnessTest, HoverIsUprightWithWeightThrust) {
  const vehicle::VehicleModel params = PaperVehicleModel();
  FlatOutput flat;
  flat.position = Eigen::Vector3d(1, 2, 3);
  const ReferencePoint r = CalcReferencePoint(flat, params, 4.5);
  EXPECT_EQ(r.time_s, 4.5);
  EXPECT_EQ(r.position, flat.position);
  EXPECT_DOUBLE_EQ(r.collective_thrust_n, 1.15 * 9.81);
  EXPECT_EQ(r.thrust_axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(r.attitude.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_EQ(r.thrust_axis_rate, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.body_rates, Eigen::Vector3d::Zero());
}

TEST(FlatnessTest, YawAveragedDrag) {
  const vehicle::VehicleModel params = PaperVehicleModel();
  EXPECT_EQ(CalcYawAveragedDrag(params), Eigen::Vector3d(0.49, 0.49, 0.65));
  // It is the mean of R_z(psi) D R_z(psi)^T over a turn (the file comment's claim).
  Eigen::Matrix3d mean = Eigen::Matrix3d::Zero();
  const int n = 360;
  for (int i = 0; i < n; ++i) {
    const Eigen::Matrix3d rz = Eigen::AngleAxisd(2 * 3.14159265358979323846 * i / n, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    mean += rz * params.drag_kg_s.asDiagonal() * rz.transpose() / n;
  }
  EXPECT_LT((mean - Eigen::Matrix3d(CalcYawAveragedDrag(params).asDiagonal())).norm(), 1e-14);
}

// Along the lemniscate: T z_b = m (a + g e_z) + D_avg v (Eq. 2 with D_avg), the attitude,
// and the rates against central differences.
TEST(FlatnessTest, LemniscateReferenceSatisfiesTheModel) {
  const vehicle::VehicleModel params = PaperVehicleModel();
  const Lemniscate lem;
  const Eigen::Vector3d d = CalcYawAveragedDrag(params);
  const double h = 1e-5;
  for (double t = 0.4; t < lem.end_time(); t += 0.77) {
    const FlatOutput flat = lem.Eval(t);
    const ReferencePoint r = CalcReferencePoint(flat, params, t);
    ASSERT_TRUE(AllFinite(r));
    const Eigen::Vector3d f = params.mass_kg * (flat.acceleration + params.gravity_m_s2 * Eigen::Vector3d::UnitZ()) +
                              d.cwiseProduct(flat.velocity);
    EXPECT_LT((r.collective_thrust_n * r.thrust_axis - f).norm(), 1e-12 * f.norm()) << "t = " << t;
    EXPECT_NEAR(r.thrust_axis.norm(), 1.0, 1e-15);
    // Attitude: unit, no z component, takes e_z onto z_b; the smallest such rotation (its
    // axis is perpendicular to both).
    EXPECT_NEAR(r.attitude.norm(), 1.0, 1e-15);
    EXPECT_EQ(r.attitude.z(), 0.0);
    EXPECT_LT((r.attitude * Eigen::Vector3d::UnitZ() - r.thrust_axis).norm(), 1e-14);
    const Eigen::AngleAxisd aa(r.attitude);
    EXPECT_NEAR(aa.angle(), std::acos(r.thrust_axis.z()), 1e-7);
    // dz_b/dt against differences of z_b.
    const ReferencePoint rp = CalcReferencePoint(lem.Eval(t + h), params, t + h);
    const ReferencePoint rm = CalcReferencePoint(lem.Eval(t - h), params, t - h);
    const Eigen::Vector3d z_dot_fd = (rp.thrust_axis - rm.thrust_axis) / (2 * h);
    EXPECT_LT((z_dot_fd - r.thrust_axis_rate).norm(), 1e-7) << "t = " << t;
    EXPECT_NEAR(r.thrust_axis_rate.dot(r.thrust_axis), 0.0, 1e-15);
    // Body rates: the yaw-free frame's, vee(R^T dR/dt), x and y; z reported as 0.
    const Eigen::Matrix3d R = r.attitude.toRotationMatrix();
    const Eigen::Matrix3d rdot = (rp.attitude.toRotationMatrix() - rm.attitude.toRotationMatrix()) / (2 * h);
    const Eigen::Matrix3d w_hat = R.transpose() * rdot;
    EXPECT_NEAR(w_hat(2, 1), r.body_rates.x(), 1e-7) << "t = " << t;
    EXPECT_NEAR(w_hat(0, 2), r.body_rates.y(), 1e-7) << "t = " << t;
    EXPECT_EQ(r.body_rates.z(), 0.0);
  }
}

// The tilt the lemniscate asks for is the one a hand calculation gives: at a pure horizontal
// acceleration a_x with no velocity, tan(tilt) = a_x / g about +y.
TEST(FlatnessTest, PureHorizontalAccelerationTiltsAboutY) {
  const vehicle::VehicleModel params = PaperVehicleModel();
  FlatOutput flat;
  flat.acceleration = Eigen::Vector3d(2.0, 0.0, 0.0);
  const ReferencePoint r = CalcReferencePoint(flat, params, 0.0);
  const Eigen::AngleAxisd aa(r.attitude);
  EXPECT_NEAR(aa.angle(), std::atan2(2.0, 9.81), 1e-14);
  EXPECT_LT((aa.axis() - Eigen::Vector3d::UnitY()).norm(), 1e-14);
  EXPECT_NEAR(r.collective_thrust_n, 1.15 * std::hypot(2.0, 9.81), 1e-12);
}

TEST(FlatnessTest, FreeFallAndInversionGiveNoNaN) {
  const vehicle::VehicleModel params = PaperVehicleModel();
  FlatOutput flat;
  flat.acceleration = Eigen::Vector3d(0, 0, -9.81);  // exactly the free fall: f = 0
  flat.jerk = Eigen::Vector3d(1, -2, 3);
  ReferencePoint r = CalcReferencePoint(flat, params, 1.0);
  EXPECT_TRUE(AllFinite(r));
  EXPECT_EQ(r.collective_thrust_n, 0.0);
  EXPECT_EQ(r.thrust_axis, Eigen::Vector3d::UnitZ());
  EXPECT_EQ(r.attitude.coeffs(), Eigen::Quaterniond::Identity().coeffs());
  EXPECT_EQ(r.thrust_axis_rate, Eigen::Vector3d::Zero());
  EXPECT_EQ(r.body_rates, Eigen::Vector3d::Zero());
  // Just under the threshold: the same; just above: the formulas, finite.
  flat.acceleration.x() = 0.5 * kFreeFallThrustN / params.mass_kg;
  r = CalcReferencePoint(flat, params, 1.0);
  EXPECT_TRUE(AllFinite(r));
  EXPECT_EQ(r.thrust_axis, Eigen::Vector3d::UnitZ());
  flat.acceleration.x() = 4.0 * kFreeFallThrustN / params.mass_kg;
  r = CalcReferencePoint(flat, params, 1.0);
  EXPECT_TRUE(AllFinite(r));
  EXPECT_LT((r.thrust_axis - Eigen::Vector3d::UnitX()).norm(), 1e-6);
  // Upside down (a = -2 g e_z): z_b = -e_z, the half turn about x.
  flat.acceleration = Eigen::Vector3d(0, 0, -2 * 9.81);
  r = CalcReferencePoint(flat, params, 1.0);
  EXPECT_TRUE(AllFinite(r));
  EXPECT_LT((r.thrust_axis + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_LT((r.attitude * Eigen::Vector3d::UnitZ() + Eigen::Vector3d::UnitZ()).norm(), 1e-15);
  EXPECT_EQ(r.attitude.z(), 0.0);
  EXPECT_NEAR(r.collective_thrust_n, 1.15 * 9.81, 1e-12);
}

}  // namespace
}  // namespace spinner::systems::planning
