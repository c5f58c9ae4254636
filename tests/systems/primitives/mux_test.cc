#include "spinner/systems/primitives/mux.h"

#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(MuxTest, StacksItsInputs) {
  Mux mux({2, 0, 3});
  ASSERT_EQ(mux.num_input_ports(), 3);
  EXPECT_EQ(mux.get_input_port(1).get_name(), "u1");
  EXPECT_EQ(mux.get_input_port(1).size(), 0);
  EXPECT_EQ(mux.get_output_port(0).size(), 5);
  EXPECT_EQ(mux.offset(2), 2);
  EXPECT_TRUE(mux.HasDirectFeedthrough(2, 0));
  auto context = mux.CreateDefaultContext();
  mux.get_input_port(0).FixValue(context.get(), Eigen::Vector2d(1.0, 2.0));
  mux.get_input_port(1).FixValue(context.get(), Eigen::VectorXd(0));
  mux.get_input_port(2).FixValue(context.get(), Eigen::Vector3d(3.0, 4.0, 5.0));
  Eigen::VectorXd expected(5);
  expected << 1.0, 2.0, 3.0, 4.0, 5.0;
  EXPECT_EQ(mux.get_output_port(0).Eval(*context), expected);
}

TEST(MuxTest, BadArgumentsNameTheProblem) {
  try {
    Mux mux(std::vector<int>{});
    FAIL() << "zero inputs were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Mux: it has zero inputs"));
  }
  try {
    Mux mux({2, -1});
    FAIL() << "a negative size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Mux: the size of input u1 is negative (-1)"));
  }
}

}  // namespace
}  // namespace spinner::systems
