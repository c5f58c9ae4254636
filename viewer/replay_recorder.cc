#include "spinner/viewer/replay_recorder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>

namespace spinner::viewer {
namespace {

template <class T>
void Check(bool ok, const char* field, const char* rule, T value) {
  if (!ok) {
    std::ostringstream os;
    os << "ReplayParams: " << field << " must be " << rule << ", got " << value;
    throw std::invalid_argument(os.str());
  }
}

}  // namespace

void ValidateReplayParams(const ReplayParams& p) {
  Check(std::isfinite(p.pose_rate_hz) && p.pose_rate_hz > 0.0 && p.pose_rate_hz <= 1e4, "pose_rate_hz",
        "in (0, 10000] Hz", p.pose_rate_hz);
  Check(std::isfinite(p.horizon_rate_hz) && p.horizon_rate_hz > 0.0 && p.horizon_rate_hz <= 1e4, "horizon_rate_hz",
        "in (0, 10000] Hz", p.horizon_rate_hz);
  Check(p.frame_points >= 2 && p.frame_points <= 1000000, "frame_points", "in [2, 1000000]", p.frame_points);
  Check(std::isfinite(p.map_period_s) && p.map_period_s > 0.0 && p.map_period_s <= 3600.0, "map_period_s",
        "in (0, 3600] s", p.map_period_s);
  Check(p.plan_samples >= 2 && p.plan_samples <= 100000, "plan_samples", "in [2, 100000]", p.plan_samples);
}

void FrameStride(int n, int budget, std::vector<int>* indices) {
  indices->clear();
  int m = std::max(0, std::min(n, budget));
  m -= m % 2;
  for (int k = 0; k < m; ++k) {
    indices->push_back(static_cast<int>(static_cast<long long>(k) * n / m));
  }
}

ReplayRecorder::ReplayRecorder(const ReplayParams& params, std::vector<RecordSink*> sinks) : params_(params) {
  ValidateReplayParams(params_);
  for (RecordSink* s : sinks) AddSink(s);
  next_.fill(-std::numeric_limits<double>::infinity());
}

void ReplayRecorder::AddSink(RecordSink* sink) {
  if (sink == nullptr) throw std::invalid_argument("ReplayRecorder: a null sink");
  sinks_.push_back(sink);
}

double ReplayRecorder::Period(Layer layer) const {
  switch (layer) {
    case Layer::kPoses: return 1.0 / params_.pose_rate_hz;
    case Layer::kHorizon: return 1.0 / params_.horizon_rate_hz;
    case Layer::kLioMap:
    case Layer::kOccupancy: return params_.map_period_s;
    case Layer::kFrames:
    case Layer::kPlans: return 0.0;
  }
  return 0.0;
}

bool ReplayRecorder::Due(Layer layer, double t) const { return t >= next_[Index(layer)] - 1e-9; }

bool ReplayRecorder::Take(Layer layer, double t) {
  if (!Due(layer, t)) return false;
  const double period = Period(layer);
  if (period > 0.0) next_[Index(layer)] = (std::floor(t / period + 1e-6) + 1.0) * period;
  return true;
}

void ReplayRecorder::Pass(Layer layer, double t) { Take(layer, t); }

void ReplayRecorder::Send(Layer layer) {
  for (RecordSink* s : sinks_) s->Write(layer, buffer_.data(), buffer_.size());
  ++count_[Index(layer)];
}

void ReplayRecorder::RecordPose(const PoseRecord& r) {
  if (!Take(Layer::kPoses, r.t)) return;
  EncodePose(r, &buffer_);
  Send(Layer::kPoses);
}

void ReplayRecorder::RecordHorizon(const HorizonRecord& r) {
  if (!Take(Layer::kHorizon, r.t)) return;
  EncodeHorizon(r, &buffer_);
  Send(Layer::kHorizon);
}

void ReplayRecorder::RecordFrame(const FrameRecord& r) {
  EncodeFrame(r, &buffer_);
  Send(Layer::kFrames);
}

void ReplayRecorder::RecordMap(const MapRecord& r) {
  if (!Take(Layer::kLioMap, r.t)) return;
  EncodeMap(r, &buffer_);
  Send(Layer::kLioMap);
}

void ReplayRecorder::RecordOccupancy(const OccupancyRecord& r) {
  if (!Take(Layer::kOccupancy, r.t)) return;
  EncodeOccupancy(r, &buffer_);
  Send(Layer::kOccupancy);
}

void ReplayRecorder::RecordPlan(const PlanRecord& r) {
  EncodePlan(r, &buffer_);
  Send(Layer::kPlans);
}

}  // namespace spinner::viewer
