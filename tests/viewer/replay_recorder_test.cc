// ReplayRecorder: the rates, the fan-out to every sink, the frame stride, and its parameters'
// errors.
#include "spinner/viewer/replay_recorder.h"

#include <vector>

#include <gtest/gtest.h>

#include "tests/test_utilities/expect_message.h"

namespace spinner::viewer {
namespace {

struct CollectingSink : RecordSink {
  std::vector<std::pair<Layer, Bytes>> records;
  void Write(Layer layer, const std::uint8_t* payload, std::size_t bytes) override {
    records.emplace_back(layer, Bytes(payload, payload + bytes));
  }
};

TEST(ReplayRecorderTest, PosesAreTakenAtTheFirstCallAtOrAfterEachPeriodAndGoToEverySink) {
  CollectingSink a, b;
  ReplayParams p;
  p.pose_rate_hz = 100.0;
  ReplayRecorder recorder(p, {&a});
  recorder.AddSink(&b);
  // Calls every 2.5 ms for 0.1 s: records at 0, 0.01, ..., 0.1 (the calls on the grid).
  for (int k = 0; k <= 40; ++k) {
    PoseRecord r;
    r.t = 0.0025 * k;
    recorder.RecordPose(r);
  }
  ASSERT_EQ(a.records.size(), 11u);
  ASSERT_EQ(b.records.size(), 11u);
  EXPECT_EQ(recorder.records(Layer::kPoses), 11u);
  for (std::size_t i = 0; i < a.records.size(); ++i) {
    EXPECT_NEAR(RecordTime(a.records[i].second.data(), a.records[i].second.size()), 0.01 * i, 1e-12);
    EXPECT_EQ(a.records[i].second, b.records[i].second);
  }
  // Off the grid (every 7 ms): the first call after each 10 ms multiple.
  CollectingSink c;
  ReplayRecorder off(p, {&c});
  for (int k = 0; k < 10; ++k) {
    PoseRecord r;
    r.t = 0.007 * k;
    off.RecordPose(r);
  }
  std::vector<double> times;
  for (const auto& [layer, bytes] : c.records) times.push_back(RecordTime(bytes.data(), bytes.size()));
  const std::vector<double> expected{0.0, 0.014, 0.021, 0.035, 0.042, 0.056, 0.063};
  ASSERT_EQ(times.size(), expected.size());
  for (std::size_t i = 0; i < times.size(); ++i) EXPECT_NEAR(times[i], expected[i], 1e-12);
}

TEST(ReplayRecorderTest, FramesAndPlansAreAllTakenTheMapAtItsPeriod) {
  CollectingSink s;
  ReplayParams p;
  p.map_period_s = 0.5;
  ReplayRecorder recorder(p, {&s});
  EXPECT_TRUE(recorder.Due(Layer::kLioMap, 0.0));
  recorder.RecordMap({0.0, 0, {}});
  EXPECT_FALSE(recorder.Due(Layer::kLioMap, 0.4));
  EXPECT_TRUE(recorder.Due(Layer::kLioMap, 0.5));
  EXPECT_TRUE(recorder.Due(Layer::kOccupancy, 0.4));  // its own clock
  EXPECT_TRUE(recorder.Due(Layer::kFrames, 0.4));
  recorder.Pass(Layer::kOccupancy, 0.4);  // nothing new: the next is due at 0.5
  EXPECT_FALSE(recorder.Due(Layer::kOccupancy, 0.45));
  EXPECT_TRUE(recorder.Due(Layer::kOccupancy, 0.5));
  recorder.RecordPlan({0.1, 0.1, 1.0, {{0, 0, 0}, {1, 1, 1}}});
  recorder.RecordPlan({0.15, 0.15, 1.0, {{0, 0, 0}, {1, 1, 1}}});
  EXPECT_EQ(recorder.records(Layer::kPlans), 2u);
  EXPECT_EQ(recorder.records(Layer::kLioMap), 1u);
  EXPECT_EQ(s.records.size(), 3u);
}

TEST(ReplayRecorderTest, FrameStrideIsEvenAndSpreadThroughTheFrame) {
  std::vector<int> idx;
  FrameStride(10, 4, &idx);
  EXPECT_EQ(idx, (std::vector<int>{0, 2, 5, 7}));
  FrameStride(5, 2000, &idx);  // fewer points than the budget: all but one, to an even count
  EXPECT_EQ(idx, (std::vector<int>{0, 1, 2, 3}));
  FrameStride(9000, 2000, &idx);
  ASSERT_EQ(idx.size(), 2000u);
  EXPECT_EQ(idx.back(), 1999 * 9000 / 2000);
  FrameStride(1, 2000, &idx);
  EXPECT_TRUE(idx.empty());
}

TEST(ReplayRecorderTest, BadParametersNameTheField) {
  ReplayParams p;
  p.pose_rate_hz = 0.0;
  EXPECT_MESSAGE(ValidateReplayParams(p), "ReplayParams", "pose_rate_hz", "(0, 10000]");
  p = ReplayParams();
  p.frame_points = 1;
  EXPECT_MESSAGE(ValidateReplayParams(p), "frame_points");
  p = ReplayParams();
  p.map_period_s = -1.0;
  EXPECT_MESSAGE(ReplayRecorder(p, {}), "map_period_s");
  p = ReplayParams();
  p.plan_samples = 1;
  EXPECT_MESSAGE(ValidateReplayParams(p), "plan_samples");
  p = ReplayParams();
  p.horizon_rate_hz = NAN;
  EXPECT_MESSAGE(ValidateReplayParams(p), "horizon_rate_hz");
  EXPECT_MESSAGE(ReplayRecorder(ReplayParams(), {nullptr}), "null sink");
}

}  // namespace
}  // namespace spinner::viewer
