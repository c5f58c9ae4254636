#include "spinner/systems/primitives/demux.h"

#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/systems/primitives/mux.h"

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

TEST(DemuxTest, SplitsItsInput) {
  Demux demux({1, 3});
  EXPECT_EQ(demux.get_input_port(0).size(), 4);
  ASSERT_EQ(demux.num_output_ports(), 2);
  EXPECT_EQ(demux.get_output_port(1).get_name(), "y1");
  EXPECT_EQ(demux.get_output_port(1).size(), 3);
  EXPECT_EQ(demux.offset(1), 1);
  EXPECT_TRUE(demux.HasDirectFeedthrough(0, 1));
  auto context = demux.CreateDefaultContext();
  demux.get_input_port(0).FixValue(context.get(), Eigen::Vector4d(9.0, 8.0, 7.0, 6.0));
  EXPECT_EQ(demux.get_output_port(0).Eval(*context), Eigen::VectorXd::Constant(1, 9.0));
  EXPECT_EQ(demux.get_output_port(1).Eval(*context), Eigen::Vector3d(8.0, 7.0, 6.0));
}

TEST(DemuxTest, RoundTrip) {
  // Quaternion + position -> pose [7] -> quaternion, position.
  DiagramBuilder builder;
  auto* mux = builder.AddNamedSystem<Mux>("pack", std::vector<int>{4, 3});
  auto* demux = builder.AddNamedSystem<Demux>("unpack", std::vector<int>{4, 3});
  builder.Connect(*mux, *demux);
  builder.ExportInput(mux->get_input_port(0), "q");
  builder.ExportInput(mux->get_input_port(1), "p");
  builder.ExportOutput(demux->get_output_port(0), "q");
  builder.ExportOutput(demux->get_output_port(1), "p");
  auto diagram = builder.Build();
  auto context = diagram->CreateDefaultContext();
  const Eigen::Vector4d q(0.5, -0.5, 0.5, -0.5);
  const Eigen::Vector3d p(1.0, 2.0, -3.0);
  diagram->get_input_port(0).FixValue(context.get(), q);
  diagram->get_input_port(1).FixValue(context.get(), p);
  EXPECT_EQ(diagram->get_output_port(0).Eval(*context), Eigen::VectorXd(q));
  EXPECT_EQ(diagram->get_output_port(1).Eval(*context), Eigen::VectorXd(p));
}

TEST(DemuxTest, BadArgumentsNameTheProblem) {
  try {
    Demux demux(std::vector<int>{});
    FAIL() << "zero outputs were accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Demux: it has zero outputs"));
  }
  try {
    Demux demux({3, 1, -2});
    FAIL() << "a negative size was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("Demux: the size of output y2 is negative (-2)"));
  }
}

}  // namespace
}  // namespace spinner::systems
