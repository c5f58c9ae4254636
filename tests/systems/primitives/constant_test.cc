#include "spinner/systems/primitives/constant.h"

#include <limits>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/systems/primitives/constant_value.h"

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(ConstantTest, OutputsItsValue) {
  const Eigen::Vector3d value(1.5, -2.0, 0.25);
  Constant constant(value);
  EXPECT_EQ(constant.num_input_ports(), 0);
  ASSERT_EQ(constant.num_output_ports(), 1);
  EXPECT_EQ(constant.get_output_port(0).get_name(), "y");
  EXPECT_EQ(constant.get_output_port(0).size(), 3);
  auto context = constant.CreateDefaultContext();
  const Eigen::VectorXd& y = constant.get_output_port(0).Eval(*context);
  EXPECT_EQ(y, Eigen::VectorXd(value));
}

TEST(ConstantTest, OutputDependsOnStateOnly) {
  Constant constant(Eigen::Vector2d(1.0, 2.0));
  const auto& port = static_cast<const LeafOutputPort&>(constant.get_output_port(0));
  EXPECT_EQ(port.dependence(), OutputDependence::kStateOnly);
  EXPECT_FALSE(constant.HasAnyDirectFeedthrough());
}

TEST(ConstantTest, ValueIsPerContext) {
  Constant constant(Eigen::Vector2d(1.0, 2.0));
  auto a = constant.CreateDefaultContext();
  auto b = constant.CreateDefaultContext();
  EXPECT_EQ(constant.get_output_port(0).Eval(*a), Eigen::Vector2d(1.0, 2.0));  // cached now
  constant.set_value(a.get(), Eigen::Vector2d(-3.0, 4.0));
  EXPECT_EQ(constant.get_output_port(0).Eval(*a), Eigen::Vector2d(-3.0, 4.0));
  EXPECT_EQ(constant.get_output_port(0).Eval(*b), Eigen::Vector2d(1.0, 2.0));
  EXPECT_EQ(constant.get_value(*a), Eigen::Vector2d(-3.0, 4.0));
}

TEST(ConstantTest, BadArgumentsNameTheProblem) {
  try {
    Constant constant{Eigen::VectorXd()};
    FAIL() << "an empty value was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Constant: the value is empty"));
  }
  try {
    Constant constant(Eigen::Vector3d(0.0, std::numeric_limits<double>::quiet_NaN(), 1.0));
    FAIL() << "a NaN value was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Constant: value[1] = nan is not finite"));
  }
  Constant constant(Eigen::Vector2d(1.0, 2.0));
  constant.set_name("thrust_ref");
  auto context = constant.CreateDefaultContext();
  try {
    constant.set_value(context.get(), Eigen::Vector3d::Zero());
    FAIL() << "a value of the wrong size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("thrust_ref"));
    EXPECT_THAT(e.what(), HasSubstr("has size 2, got a vector of size 3"));
  }
}

TEST(ConstantValueTest, OutputsAnAbstractValue) {
  ConstantValue<std::string> source("hover");
  EXPECT_EQ(source.num_input_ports(), 0);
  EXPECT_EQ(source.get_output_port(0).get_data_type(), PortDataType::kAbstract);
  auto context = source.CreateDefaultContext();
  EXPECT_EQ(source.get_output_port(0).Eval<std::string>(*context), "hover");
  context->SetTime(1.0);  // recomputes into the cached value
  EXPECT_EQ(source.get_output_port(0).Eval<std::string>(*context), "hover");
  const auto& port = static_cast<const LeafOutputPort&>(source.get_output_port(0));
  EXPECT_EQ(port.dependence(), OutputDependence::kStateOnly);
}

}  // namespace
}  // namespace spinner::systems
