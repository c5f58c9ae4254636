#include "spinner/systems/primitives/gain.h"

#include <limits>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(GainTest, MatrixGain) {
  Eigen::MatrixXd D(2, 3);
  // clang-format off
  D << 1.0, 2.0, 3.0,
      -1.0, 0.5, 0.0;
  // clang-format on
  Gain gain(D);
  EXPECT_EQ(gain.get_input_port(0).get_name(), "u");
  EXPECT_EQ(gain.get_input_port(0).size(), 3);
  EXPECT_EQ(gain.get_output_port(0).get_name(), "y");
  EXPECT_EQ(gain.get_output_port(0).size(), 2);
  EXPECT_TRUE(gain.HasDirectFeedthrough(0, 0));
  EXPECT_FALSE(gain.is_scalar());
  auto context = gain.CreateDefaultContext();
  gain.get_input_port(0).FixValue(context.get(), Eigen::Vector3d(1.0, 2.0, -1.0));
  // [1 + 4 - 3, -1 + 1 + 0]
  EXPECT_EQ(gain.get_output_port(0).Eval(*context), Eigen::Vector2d(2.0, 0.0));
}

TEST(GainTest, ScalarGain) {
  Gain gain(2.5, 3);
  EXPECT_TRUE(gain.is_scalar());
  EXPECT_EQ(gain.get_D(), 2.5 * Eigen::Matrix3d::Identity());
  EXPECT_EQ(gain.get_input_port(0).size(), 3);
  EXPECT_EQ(gain.get_output_port(0).size(), 3);
  auto context = gain.CreateDefaultContext();
  gain.get_input_port(0).FixValue(context.get(), Eigen::Vector3d(1.0, -2.0, 0.4));
  EXPECT_EQ(gain.get_output_port(0).Eval(*context), Eigen::Vector3d(2.5, -5.0, 1.0));
  gain.get_input_port(0).FixValue(context.get(), Eigen::Vector3d(4.0, 0.0, 0.0));
  EXPECT_EQ(gain.get_output_port(0).Eval(*context), Eigen::Vector3d(10.0, 0.0, 0.0));
}

TEST(GainTest, BadArgumentsNameTheProblem) {
  try {
    Gain gain{Eigen::MatrixXd(0, 3)};
    FAIL() << "an empty matrix was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Gain: the matrix D is empty (0 x 3)"));
  }
  try {
    Gain gain(1.0, 0);
    FAIL() << "size 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Gain(k, n): the size n must be >= 1, got 0"));
  }
  try {
    Gain gain(std::numeric_limits<double>::infinity(), 2);
    FAIL() << "k = inf was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Gain(k, n): k = inf is not finite"));
  }
  Eigen::MatrixXd D = Eigen::MatrixXd::Ones(2, 2);
  D(1, 0) = std::numeric_limits<double>::quiet_NaN();
  try {
    Gain gain(D);
    FAIL() << "a NaN entry was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Gain: D(1, 0) = nan is not finite"));
  }
}

}  // namespace
}  // namespace spinner::systems
