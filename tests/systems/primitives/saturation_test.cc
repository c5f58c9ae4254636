#include "spinner/systems/primitives/saturation.h"

#include <cmath>
#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(SaturationTest, ClampsEachElement) {
  Saturation saturation(Eigen::Vector3d(-1.0, 0.0, -kInf), Eigen::Vector3d(1.0, 2.0, kInf));
  EXPECT_EQ(saturation.size(), 3);
  EXPECT_TRUE(saturation.HasDirectFeedthrough(0, 0));
  auto context = saturation.CreateDefaultContext();
  const auto& u = saturation.get_input_port(0);
  const auto& y = saturation.get_output_port(0);
  u.FixValue(context.get(), Eigen::Vector3d(-3.0, 1.0, 1e300));
  EXPECT_EQ(y.Eval(*context), Eigen::Vector3d(-1.0, 1.0, 1e300));
  u.FixValue(context.get(), Eigen::Vector3d(5.0, -1.0, -1e300));
  EXPECT_EQ(y.Eval(*context), Eigen::Vector3d(1.0, 0.0, -1e300));
  u.FixValue(context.get(), Eigen::Vector3d(1.0, 2.0, 0.0));  // on the limits
  EXPECT_EQ(y.Eval(*context), Eigen::Vector3d(1.0, 2.0, 0.0));
}

TEST(SaturationTest, ScalarLimitsAndNaN) {
  Saturation saturation(0.0, 16000.0, 3);  // e.g. rotor speeds [rpm]
  EXPECT_EQ(saturation.get_min(), Eigen::Vector3d::Zero());
  EXPECT_EQ(saturation.get_max(), Eigen::Vector3d::Constant(16000.0));
  auto context = saturation.CreateDefaultContext();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  saturation.get_input_port(0).FixValue(context.get(), Eigen::Vector3d(-5.0, nan, 20000.0));
  const Eigen::VectorXd& y = saturation.get_output_port(0).Eval(*context);
  EXPECT_EQ(y[0], 0.0);
  EXPECT_TRUE(std::isnan(y[1]));  // a fault stays visible
  EXPECT_EQ(y[2], 16000.0);
}

TEST(SaturationTest, BadArgumentsNameTheProblem) {
  try {
    Saturation saturation(Eigen::Vector3d(0.0, 0.0, 3.0), Eigen::Vector3d(1.0, 1.0, 1.0));
    FAIL() << "min > max was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Saturation: min > max at index 2 (3 > 1)"));
  }
  try {
    Saturation saturation(Eigen::Vector2d(0.0, 0.0), Eigen::Vector3d(1.0, 1.0, 1.0));
    FAIL() << "limits of different sizes were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Saturation: min has size 2 but max has size 3"));
  }
  try {
    Saturation saturation(Eigen::Vector2d(0.0, std::numeric_limits<double>::quiet_NaN()),
                          Eigen::Vector2d(1.0, 1.0));
    FAIL() << "a NaN limit was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Saturation: the limits at index 1 are [nan, 1]"));
  }
  try {
    Saturation saturation(1.0, 0.0, 2);
    FAIL() << "min > max was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Saturation: min > max at index 0 (1 > 0)"));
  }
  try {
    Saturation saturation(0.0, 1.0, 0);
    FAIL() << "size 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("the size n must be >= 1, got 0"));
  }
}

}  // namespace
}  // namespace spinner::systems
