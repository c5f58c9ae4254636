#include "spinner/systems/primitives/vector_log.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/runge_kutta4_integrator.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/primitives/constant.h"
#include "spinner/systems/primitives/integrator_block.h"

namespace spinner::systems {
namespace {

using ::testing::HasSubstr;

// rate -> ramp -> log, the ramp u(t) = 1 + 2 t.
struct RampLog {
  std::unique_ptr<Diagram> diagram;
  const VectorLog* log = nullptr;
};

RampLog BuildRampLog(const VectorLogOptions& options) {
  DiagramBuilder builder;
  auto* rate = builder.AddNamedSystem<Constant>("rate", Eigen::VectorXd::Constant(1, 2.0));
  auto* ramp = builder.AddNamedSystem<IntegratorBlock>("ramp", Eigen::VectorXd::Constant(1, 1.0));
  auto* log = builder.AddNamedSystem<VectorLog>("log", 1, options);
  builder.Connect(*rate, *ramp);
  builder.Connect(*ramp, *log);
  RampLog result;
  result.log = log;
  result.diagram = builder.Build();
  return result;
}

TEST(VectorLogTest, Ports) {
  VectorLog log(3);
  ASSERT_EQ(log.num_input_ports(), 1);
  EXPECT_EQ(log.get_input_port(0).get_name(), "u");
  EXPECT_EQ(log.get_input_port(0).size(), 3);
  EXPECT_EQ(log.num_output_ports(), 0);
  EXPECT_EQ(log.per_step_publish_events().size(), 1u);
  EXPECT_TRUE(log.periodic_events().empty());
  VectorLogOptions options;
  options.period = 0.01;
  VectorLog periodic(3, options);
  EXPECT_TRUE(periodic.per_step_publish_events().empty());
  ASSERT_EQ(periodic.periodic_events().size(), 1u);
  EXPECT_EQ(periodic.periodic_events()[0].kind, EventKind::kPublish);
  EXPECT_EQ(periodic.periodic_events()[0].period, 0.01);
}

TEST(VectorLogTest, PerStepRecordsInitializeAndEveryStep) {
  RampLog ramp = BuildRampLog(VectorLogOptions());
  Simulator simulator(*ramp.diagram);
  simulator.ResetIntegrator<RungeKutta4Integrator>(0.01);
  simulator.AdvanceTo(0.5);
  const VectorLogRecord& log =
      ramp.log->GetLog(ramp.diagram->GetSubsystemContext(*ramp.log, simulator.get_context()));
  EXPECT_EQ(simulator.get_statistics().steps, 50);
  ASSERT_EQ(log.num_samples(), 1 + 50);
  EXPECT_EQ(log.time(0), 0.0);
  EXPECT_EQ(log.value(0)[0], 1.0);
  for (int k = 0; k < log.num_samples(); ++k) {
    EXPECT_NEAR(log.time(k), 0.01 * k, 1e-12);
    EXPECT_NEAR(log.value(k)[0], 1.0 + 2.0 * log.time(k), 1e-12);
  }
  EXPECT_EQ(log.times().back(), 0.5);
  EXPECT_EQ(log.data().rows(), 1);
  EXPECT_EQ(log.data().cols(), 51);
}

TEST(VectorLogTest, PeriodicRecordsAtTheEventTimes) {
  VectorLogOptions options;
  options.period = 0.01;
  RampLog ramp = BuildRampLog(options);
  Simulator simulator(*ramp.diagram);
  simulator.AdvanceTo(1.0);
  const Context& context = ramp.diagram->GetSubsystemContext(*ramp.log, simulator.get_context());
  const VectorLogRecord& log = ramp.log->GetLog(context);
  // Events at t_k = k * 0.01 in [0, 1): k = 0 .. 99; the one at 1.0 is pending.
  ASSERT_EQ(log.num_samples(), 100);
  for (int k = 0; k < 100; ++k) {
    EXPECT_EQ(log.time(k), k * 0.01) << "k = " << k;  // t_k from k, never a running sum
    EXPECT_NEAR(log.value(k)[0], 1.0 + 2.0 * k * 0.01, 1e-12);
  }
  simulator.AdvancePendingEvents();
  ASSERT_EQ(log.num_samples(), 101);
  EXPECT_EQ(log.time(100), 1.0);
  EXPECT_NEAR(log.value(100)[0], 3.0, 1e-12);
}

TEST(VectorLogTest, PeriodicWithOffset) {
  VectorLogOptions options;
  options.period = 0.25;
  options.offset = 0.1;
  RampLog ramp = BuildRampLog(options);
  Simulator simulator(*ramp.diagram);
  simulator.AdvanceTo(1.0);
  const VectorLogRecord& log =
      ramp.log->GetLog(ramp.diagram->GetSubsystemContext(*ramp.log, simulator.get_context()));
  EXPECT_EQ(log.times(), (std::vector<double>{0.1, 0.35, 0.6, 0.85}));
}

TEST(VectorLogTest, RecordIsPerContextAndForcedPublishRecords) {
  VectorLog log(2);
  auto a = log.CreateDefaultContext();
  auto b = log.CreateDefaultContext();
  log.get_input_port(0).FixValue(a.get(), Eigen::Vector2d(1.0, 2.0));
  log.get_input_port(0).FixValue(b.get(), Eigen::Vector2d(3.0, 4.0));
  a->SetTime(0.5);
  log.ForcedPublish(*a);
  log.ForcedPublish(*a);
  EXPECT_EQ(log.GetLog(*a).num_samples(), 2);
  EXPECT_EQ(log.GetLog(*a).time(1), 0.5);
  EXPECT_EQ(log.GetLog(*a).value(1), Eigen::Vector2d(1.0, 2.0));
  EXPECT_EQ(log.GetLog(*b).num_samples(), 0);
  log.GetMutableLog(*a).Clear();
  EXPECT_EQ(log.GetLog(*a).num_samples(), 0);
}

TEST(VectorLogTest, ReserveKeepsTheRecordInPlace) {
  VectorLogOptions options;
  options.reserve = 1001;
  RampLog ramp = BuildRampLog(options);
  Simulator simulator(*ramp.diagram);
  const Context& context = ramp.diagram->GetSubsystemContext(*ramp.log, simulator.get_context());
  const VectorLogRecord& log = ramp.log->GetLog(context);
  EXPECT_GE(log.capacity(), 1001);
  simulator.Initialize();
  const double* times_before = log.times().data();
  simulator.AdvanceTo(1.0);  // 1000 steps of 1 ms, plus Initialize: 1001 samples
  ASSERT_EQ(log.num_samples(), 1001);
  EXPECT_EQ(log.times().data(), times_before);  // never reallocated
}

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> fields;
  std::stringstream ss(line);
  std::string field;
  while (std::getline(ss, field, ',')) fields.push_back(field);
  return fields;
}

TEST(VectorLogTest, CsvRoundTripsExactly) {
  VectorLog log(3);
  auto context = log.CreateDefaultContext();
  const std::vector<Eigen::Vector3d> values = {{0.1, 1.0 / 3.0, 3.141592653589793},
                                               {-1e-300, 6.02214076e23, -0.0},
                                               {2.0 / 7.0, 1e-5, 123456.789}};
  const std::vector<double> times = {0.0, 0.1, 1.0 / 3.0};
  for (size_t k = 0; k < values.size(); ++k) {
    context->SetTime(times[k]);
    log.get_input_port(0).FixValue(context.get(), values[k]);
    log.ForcedPublish(*context);
  }
  const std::string path = ::testing::TempDir() + "vector_log_test_round_trip.csv";
  log.WriteCsv(*context, path, {"x_m", "y_m", "yaw_rad"});
  std::ifstream in(path);
  ASSERT_TRUE(in.good());
  std::string line;
  ASSERT_TRUE(std::getline(in, line));
  EXPECT_EQ(line, "t,x_m,y_m,yaw_rad");
  size_t k = 0;
  for (; std::getline(in, line); ++k) {
    ASSERT_LT(k, values.size());
    const std::vector<std::string> fields = Split(line);
    ASSERT_EQ(fields.size(), 4u) << line;
    EXPECT_EQ(std::strtod(fields[0].c_str(), nullptr), times[k]) << line;
    for (int i = 0; i < 3; ++i) {
      EXPECT_EQ(std::strtod(fields[static_cast<size_t>(i + 1)].c_str(), nullptr), values[k][i])
          << line;
    }
  }
  EXPECT_EQ(k, values.size());
  std::remove(path.c_str());
}

TEST(VectorLogTest, CsvErrorsNameTheProblem) {
  VectorLog log(2);
  log.set_name("pose_log");
  auto context = log.CreateDefaultContext();
  const std::string path = ::testing::TempDir() + "vector_log_test_errors.csv";
  try {
    log.WriteCsv(*context, path, {"x"});
    FAIL() << "one name for a log of size 2 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("pose_log"));
    EXPECT_THAT(e.what(), HasSubstr("1 column names (x) for a log of size 2"));
  }
  try {
    log.WriteCsv(*context, path, {"x", "y,z"});
    FAIL() << "a name with a comma was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("column name 1 ('y,z')"));
  }
  try {
    log.WriteCsv(*context, "/nonexistent_dir_for_vector_log_test/out.csv", {"x", "y"});
    FAIL() << "an unwritable path was accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot open '/nonexistent_dir_for_vector_log_test/out.csv'"));
  }
}

TEST(VectorLogTest, BadArgumentsNameTheProblem) {
  try {
    VectorLog log(0);
    FAIL() << "size 0 was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("VectorLog: the input size must be >= 1, got 0"));
  }
  VectorLogOptions options;
  options.period = -0.01;
  try {
    VectorLog log(1, options);
    FAIL() << "a negative period was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("VectorLog: the period must be >= 0 and finite"));
    EXPECT_THAT(e.what(), HasSubstr("got -0.01 s"));
  }
  options = VectorLogOptions();
  options.reserve = -5;
  try {
    VectorLog log(1, options);
    FAIL() << "a negative reserve was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), HasSubstr("VectorLog: reserve must be >= 0 samples, got -5"));
  }
}

}  // namespace
}  // namespace spinner::systems
