#include "spinner/systems/primitives/adder.h"

#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(AdderTest, SumsItsInputs) {
  Adder adder(3, 2);
  ASSERT_EQ(adder.num_input_ports(), 3);
  EXPECT_EQ(adder.get_input_port(0).get_name(), "u0");
  EXPECT_EQ(adder.get_input_port(2).get_name(), "u2");
  EXPECT_EQ(adder.get_output_port(0).get_name(), "y");
  EXPECT_EQ(adder.get_output_port(0).size(), 2);
  for (int i = 0; i < 3; ++i) EXPECT_TRUE(adder.HasDirectFeedthrough(i, 0));
  auto context = adder.CreateDefaultContext();
  adder.get_input_port(0).FixValue(context.get(), Eigen::Vector2d(1.0, 2.0));
  adder.get_input_port(1).FixValue(context.get(), Eigen::Vector2d(10.0, 20.0));
  adder.get_input_port(2).FixValue(context.get(), Eigen::Vector2d(-0.5, 0.25));
  EXPECT_EQ(adder.get_output_port(0).Eval(*context), Eigen::Vector2d(10.5, 22.25));
}

TEST(AdderTest, Signs) {
  Adder adder(std::vector<double>{+1.0, -1.0, -1.0}, 2);
  EXPECT_EQ(adder.signs(), (std::vector<double>{1.0, -1.0, -1.0}));
  auto context = adder.CreateDefaultContext();
  adder.get_input_port(0).FixValue(context.get(), Eigen::Vector2d(5.0, 1.0));
  adder.get_input_port(1).FixValue(context.get(), Eigen::Vector2d(2.0, 3.0));
  adder.get_input_port(2).FixValue(context.get(), Eigen::Vector2d(0.5, -1.0));
  EXPECT_EQ(adder.get_output_port(0).Eval(*context), Eigen::Vector2d(2.5, -1.0));
}

TEST(AdderTest, BadArgumentsNameTheProblem) {
  try {
    Adder adder(0, 3);
    FAIL() << "zero inputs were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Adder: the number of inputs must be >= 1, got 0"));
  }
  try {
    Adder adder(std::vector<double>{}, 3);
    FAIL() << "zero signs were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Adder: it has zero inputs"));
  }
  try {
    Adder adder(std::vector<double>{1.0, 2.0}, 3);
    FAIL() << "sign 2 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Adder: sign of input u1 is 2; signs must be +1 or -1"));
  }
  try {
    Adder adder(2, 0);
    FAIL() << "size 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Adder: the input size must be >= 1, got 0"));
  }
}

}  // namespace
}  // namespace spinner::systems
