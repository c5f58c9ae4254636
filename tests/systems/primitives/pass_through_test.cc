#include "spinner/systems/primitives/pass_through.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/systems/primitives/adder.h"

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(PassThroughTest, CopiesItsInput) {
  PassThrough pass(3);
  EXPECT_EQ(pass.get_input_port(0).size(), 3);
  EXPECT_EQ(pass.get_output_port(0).size(), 3);
  EXPECT_TRUE(pass.HasDirectFeedthrough(0, 0));
  auto context = pass.CreateDefaultContext();
  pass.get_input_port(0).FixValue(context.get(), Eigen::Vector3d(1.0, -2.0, 3.5));
  EXPECT_EQ(pass.get_output_port(0).Eval(*context), Eigen::Vector3d(1.0, -2.0, 3.5));
}

TEST(PassThroughTest, ALoopOfPassThroughIsAnAlgebraicLoop) {
  DiagramBuilder builder;
  auto* adder = builder.AddNamedSystem<Adder>("sum", 2, 1);
  auto* pass = builder.AddNamedSystem<PassThrough>("wire", 1);
  builder.ExportInput(adder->get_input_port(0), "r");
  builder.Connect(adder->get_output_port(0), pass->get_input_port(0));
  builder.Connect(pass->get_output_port(0), adder->get_input_port(1));
  try {
    builder.Build();
    FAIL() << "an algebraic loop was built";
  } catch (const std::logic_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("algebraic loop"));
    EXPECT_THAT(e.what(), HasSubstr("sum"));
    EXPECT_THAT(e.what(), HasSubstr("wire"));
  }
}

TEST(PassThroughTest, BadSize) {
  try {
    PassThrough pass(0);
    FAIL() << "size 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("PassThrough: the size n must be >= 1, got 0"));
  }
}

}  // namespace
}  // namespace spinner::systems
