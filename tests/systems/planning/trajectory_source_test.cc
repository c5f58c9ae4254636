// TrajectorySource: the horizon at t + k dt equals direct evaluation, the outputs follow the
// context time alone, previewing past the end holds, Calc allocates nothing, bad params.
#include "spinner/systems/planning/trajectory_source.h"

#include <limits>
#include <memory>

#include <gtest/gtest.h>

#include "spinner/systems/planning/hover_trajectory.h"
#include "spinner/systems/planning/lemniscate.h"
#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/paper_vehicle_model.h"

namespace spinner::systems::planning {
namespace {

using ::spinner::testing::PaperVehicleModel;

void ExpectSamePoint(const ReferencePoint& a, const ReferencePoint& b) {
  EXPECT_EQ(a.time_s, b.time_s);
  EXPECT_EQ(a.position, b.position);
  EXPECT_EQ(a.velocity, b.velocity);
  EXPECT_EQ(a.acceleration, b.acceleration);
  EXPECT_EQ(a.attitude.coeffs(), b.attitude.coeffs());
  EXPECT_EQ(a.thrust_axis, b.thrust_axis);
  EXPECT_EQ(a.thrust_axis_rate, b.thrust_axis_rate);
  EXPECT_EQ(a.body_rates, b.body_rates);
  EXPECT_EQ(a.collective_thrust_n, b.collective_thrust_n);
}

TEST(TrajectorySourceTest, PortsAndDefaults) {
  const TrajectorySource source(std::make_shared<Lemniscate>(), PaperVehicleModel());
  EXPECT_EQ(source.num_input_ports(), 0);
  ASSERT_EQ(source.num_output_ports(), 2);
  EXPECT_EQ(source.get_reference_output_port().get_name(), "reference");
  EXPECT_EQ(source.get_reference_output_port().size(), 9);
  EXPECT_EQ(source.get_horizon_output_port().get_name(), "horizon");
  EXPECT_EQ(source.get_horizon_output_port().size(), -1);
  for (int i = 0; i < 2; ++i) {
    const auto* port = dynamic_cast<const LeafOutputPort*>(&source.get_output_port(i));
    ASSERT_NE(port, nullptr);
    EXPECT_EQ(port->dependence(), OutputDependence::kStateOnly) << port->get_name();
  }
  EXPECT_EQ(source.horizon_steps(), 20);
  EXPECT_EQ(source.horizon_dt_s(), 0.05);
  // The model value already holds the N + 1 points.
  EXPECT_EQ(source.get_horizon_output_port().model_value().get_value<ReferenceHorizon>().points.size(), 21u);
}

TEST(TrajectorySourceTest, HorizonMatchesDirectEvaluation) {
  auto lem = std::make_shared<Lemniscate>();
  TrajectorySourceParams params;
  params.horizon_steps = 12;
  params.horizon_dt_s = 0.1;
  vehicle::VehicleModel model = PaperVehicleModel();
  model.mass_kg = 1.3;
  const TrajectorySource source(lem, model, params);
  auto context = source.CreateDefaultContext();
  for (double t : {0.0, 2.95, 7.3, lem->end_time() - 0.4}) {
    context->SetTime(t);
    const auto& horizon = source.get_horizon_output_port().Eval<ReferenceHorizon>(*context);
    EXPECT_EQ(horizon.dt_s, 0.1);
    ASSERT_EQ(horizon.points.size(), 13u);
    for (int k = 0; k <= 12; ++k) {
      const double tk = t + k * 0.1;
      ExpectSamePoint(horizon.points[static_cast<std::size_t>(k)],
                      CalcReferencePoint(lem->Eval(tk), model, tk));
    }
    const FlatOutput flat = lem->Eval(t);
    const Eigen::VectorXd& y = source.get_reference_output_port().Eval(*context);
    ASSERT_EQ(y.size(), 9);
    EXPECT_EQ(Eigen::Vector3d(y.segment<3>(0)), flat.position);
    EXPECT_EQ(Eigen::Vector3d(y.segment<3>(3)), flat.velocity);
    EXPECT_EQ(Eigen::Vector3d(y.segment<3>(6)), flat.acceleration);
  }
  // Past the end the horizon holds the centre at rest, hovering.
  context->SetTime(lem->end_time() - 0.4);
  const auto& horizon = source.get_horizon_output_port().Eval<ReferenceHorizon>(*context);
  const ReferencePoint& last = horizon.points.back();
  EXPECT_EQ(last.position, lem->params().centre_m);
  EXPECT_EQ(last.velocity, Eigen::Vector3d::Zero());
  EXPECT_DOUBLE_EQ(last.collective_thrust_n, 1.3 * 9.81);
}

TEST(TrajectorySourceTest, OutputsFollowTheContextTime) {
  const TrajectorySource source(std::make_shared<Lemniscate>(), PaperVehicleModel());
  auto context = source.CreateDefaultContext();
  context->SetTime(5.0);
  const Eigen::VectorXd y5 = source.get_reference_output_port().Eval(*context);
  const ReferenceHorizon h5 = source.get_horizon_output_port().Eval<ReferenceHorizon>(*context);
  context->SetTime(6.0);
  const Eigen::VectorXd y6 = source.get_reference_output_port().Eval(*context);
  const ReferenceHorizon h6 = source.get_horizon_output_port().Eval<ReferenceHorizon>(*context);
  EXPECT_GT((y6 - y5).norm(), 0.1);
  EXPECT_EQ(h5.points[0].time_s, 5.0);
  EXPECT_EQ(h6.points[0].time_s, 6.0);
  EXPECT_GT((h6.points[0].position - h5.points[0].position).norm(), 0.1);
  // Back at 5 s: the same values again (no hidden state).
  context->SetTime(5.0);
  EXPECT_EQ(source.get_reference_output_port().Eval(*context), y5);
  ExpectSamePoint(source.get_horizon_output_port().Eval<ReferenceHorizon>(*context).points[7], h5.points[7]);
}

// With a trajectory input: the constructor's trajectory while the handle is null, the handle's
// as soon as it holds one (a planner's), and a new handle changes the outputs at once.
TEST(TrajectorySourceTest, FollowsItsTrajectoryInput) {
  TrajectorySourceParams p;
  p.trajectory_input = true;
  const auto hover = std::make_shared<HoverTrajectory>(Eigen::Vector3d(1, 2, 3));
  const TrajectorySource source(hover, PaperVehicleModel(), p);
  EXPECT_EQ(source.num_input_ports(), 1);
  EXPECT_EQ(source.get_trajectory_input_port().get_name(), "trajectory");
  auto context = source.CreateDefaultContext();
  context->SetTime(5.0);
  source.get_trajectory_input_port().FixValue(context.get(), TrajectoryHandle());
  EXPECT_EQ(Eigen::Vector3d(source.get_reference_output_port().Eval(*context).head<3>()), Eigen::Vector3d(1, 2, 3));
  const auto lemniscate = std::make_shared<Lemniscate>();
  source.get_trajectory_input_port().FixValue(context.get(), TrajectoryHandle{lemniscate, 1});
  EXPECT_EQ(Eigen::Vector3d(source.get_reference_output_port().Eval(*context).head<3>()),
            lemniscate->Eval(5.0).position);
  const ReferenceHorizon& h = source.get_horizon_output_port().Eval<ReferenceHorizon>(*context);
  EXPECT_EQ(h.points[3].position, lemniscate->Eval(5.0 + 3 * source.horizon_dt_s()).position);
  // Without the option there is no such input.
  const TrajectorySource plain(hover, PaperVehicleModel());
  EXPECT_MESSAGE(plain.get_trajectory_input_port(), "no trajectory input");
}

TEST(TrajectorySourceTest, HoverSourceHoldsWeightThrust) {
  const TrajectorySource source(std::make_shared<HoverTrajectory>(Eigen::Vector3d(0, 0, 1)), PaperVehicleModel());
  auto context = source.CreateDefaultContext();
  context->SetTime(3.0);
  for (const ReferencePoint& r : source.get_horizon_output_port().Eval<ReferenceHorizon>(*context).points) {
    EXPECT_EQ(r.position, Eigen::Vector3d(0, 0, 1));
    EXPECT_DOUBLE_EQ(r.collective_thrust_n, 1.15 * 9.81);
  }
}

TEST(TrajectorySourceTest, CalcAllocatesNothing) {
  const TrajectorySource source(std::make_shared<Lemniscate>(), PaperVehicleModel());
  auto context = source.CreateDefaultContext();
  context->SetTime(1.0);
  source.get_reference_output_port().Eval(*context);
  source.get_horizon_output_port().Eval<ReferenceHorizon>(*context);
  long count = 0;
  {
    spinner::testing::CountAllocations counter;
    for (int i = 0; i < 10; ++i) {
      context->SetTime(2.0 + 1.7 * i);
      source.get_reference_output_port().Eval(*context);
      source.get_horizon_output_port().Eval<ReferenceHorizon>(*context);
    }
    count = counter.count();
  }
  EXPECT_EQ(count, 0);
  // The counter does see allocations.
  spinner::testing::CountAllocations counter;
  auto p = std::make_unique<ReferenceHorizon>();
  EXPECT_GE(counter.count(), 1);
}

TEST(TrajectorySourceTest, BadParamsAreNamed) {
  auto lem = std::make_shared<Lemniscate>();
  const vehicle::VehicleModel model = PaperVehicleModel();
  EXPECT_MESSAGE(TrajectorySource(nullptr, model), "TrajectorySource: trajectory must not be null");
  TrajectorySourceParams p;
  p.horizon_steps = 0;
  EXPECT_MESSAGE(TrajectorySource(lem, model, p), "TrajectorySource: horizon_steps must be >= 1, got 0");
  p = TrajectorySourceParams{};
  p.horizon_dt_s = 0.0;
  EXPECT_MESSAGE(TrajectorySource(lem, model, p), "horizon_dt_s must be positive, got 0");
  p.horizon_dt_s = std::numeric_limits<double>::infinity();
  EXPECT_MESSAGE(TrajectorySource(lem, model, p), "horizon_dt_s");
  vehicle::VehicleModel bad = model;
  bad.mass_kg = -1;
  EXPECT_MESSAGE(TrajectorySource(lem, bad), "VehicleModel: mass_kg");
}

}  // namespace
}  // namespace spinner::systems::planning
