// bench_lio: LIO time per LiDAR frame (systems/estimators/lio_filter.h), one thread.
//
// The data: the simulated Mid-360 (20,000 pulses per 0.1 s frame) and its IMU (200 Hz,
// default noise) on a body spinning at 9.3 rad/s while it flies along the garage's south
// aisle at 0.8 m/s (PrescribedSpin), 1.4 m high -- the spinner-navigate situation. The frames
// and IMU samples are generated first (the LiDAR's ray casting is not timed); then
// BM_LioFrame feeds the LioFilter the samples and processes every frame in order, timing
// ProcessFrame alone (manual time): de-skew of every point, the range gate and downsampling,
// the iterated point-to-plane update with its neighbour searches, and the map insertion.
// Reported: median, p99 and max ms per frame over the sequence (after the first frame, which
// only builds the map), points per frame, downsampled, matched, iterations, and the pose error
// at the end against the truth (end_error_m; Google Benchmark prints 0.002 as "2m").
// BENCH_LIO_VERBOSE=1 prints every frame (error against the truth, matches, iterations,
// time). Goal: median <= 10 ms, p99 <= 20 ms.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <vector>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/study/statistics.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/systems/estimators/lio_filter.h"
#include "spinner/systems/primitives/vector_log.h"
#include "spinner/systems/sensors/imu.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/primitives/prescribed_spin.h"

namespace spinner::systems::estimators {
namespace {

using study::Percentile;

constexpr double kDurationS = 8.0;

struct Recording {
  std::vector<PointCloud> frames;
  std::vector<ImuSample> samples;
  LioParams params;
  NominalState start;
  Eigen::Isometry3d X_WI_end;
  std::vector<Eigen::Vector3d> p_WI_frame_end;  ///< the truth at each frame's end
};

const Recording& Record() {
  static const Recording rec = [] {
    Recording r;
    const physics::Scene garage = physics::MakeGarage(physics::GarageOptions{});
    LidarParams lp;
    ImuParams ip;
    SetMid360ImuMount(lp.p_BS_m, lp.q_BS, &ip);
    PrescribedSpinParams bp;
    bp.p0_m = Eigen::Vector3d(14.0, 7.5, 1.4);
    bp.v0_m_s = Eigen::Vector3d(0.8, 0.0, 0.0);
    bp.yaw_rate_rad_s = 9.3;
    DiagramBuilder builder;
    auto* body = builder.AddNamedSystem<PrescribedSpin>("body", bp);
    auto* lidar = builder.AddNamedSystem<Lidar>("lidar", garage, lp);
    auto* imu = builder.AddNamedSystem<Imu>("imu", ip);
    VectorLogOptions lo;
    lo.period = 1.0 / ip.rate_hz;
    lo.offset = 0.5 / ip.rate_hz;
    auto* log = builder.AddNamedSystem<VectorLog>("log", 7, lo);
    builder.Connect(body->get_pose_output_port(), lidar->get_pose_input_port());
    builder.Connect(body->get_pose_output_port(), imu->get_pose_input_port());
    builder.Connect(body->get_velocity_output_port(), imu->get_velocity_input_port());
    builder.Connect(body->get_acceleration_output_port(), imu->get_acceleration_input_port());
    builder.Connect(imu->get_imu_stamped_output_port(), log->get_input_port(0));
    auto diagram = builder.Build();
    Simulator sim(*diagram);
    const Context& lidar_context = diagram->GetSubsystemContext(*lidar, sim.get_context());
    for (int k = 1; k * 0.1 <= kDurationS + 1e-9; ++k) {
      sim.AdvanceTo(k * 0.1 + 0.001);
      r.frames.push_back(lidar->get_point_cloud_output_port().Eval<PointCloud>(lidar_context));
    }
    const VectorLogRecord& logged = log->GetLog(diagram->GetSubsystemContext(*log, sim.get_context()));
    for (int k = 0; k < logged.num_samples(); ++k) {
      const auto v = logged.value(k);
      if (std::isfinite(v[0])) r.samples.push_back(ImuSample{v[0], v.segment<3>(1), v.segment<3>(4)});
    }
    const Eigen::Isometry3d X_BI = Eigen::Translation3d(ip.p_BI_m) * ip.q_BI;
    r.params.X_IL = X_BI.inverse(Eigen::Isometry) * lidar->X_BS();
    const Eigen::Isometry3d X_WI0 = body->CalcPose(0.0) * X_BI;
    r.start.q_WI = Eigen::Quaterniond(X_WI0.linear());
    r.start.p_W = X_WI0.translation();
    const Eigen::Vector3d r_W = X_WI0.translation() - bp.p0_m;
    r.start.v_W = bp.v0_m_s + Eigen::Vector3d(0, 0, bp.yaw_rate_rad_s).cross(r_W);
    r.X_WI_end = body->CalcPose(r.frames.back().frame_start_time_s + 0.1) * X_BI;
    for (const PointCloud& f : r.frames) {
      r.p_WI_frame_end.push_back((body->CalcPose(f.frame_start_time_s + f.frame_duration_s) * X_BI).translation());
    }
    return r;
  }();
  return rec;
}

void BM_LioFrame(benchmark::State& state) {
  const Recording& r = Record();
  std::vector<double> ms;
  double points = 0, down = 0, matched = 0, iterations = 0, end_error = 0;
  for (auto _ : state) {
    LioFilter filter(r.params);
    filter.InitializeKnownPose(r.start, r.samples.front());
    size_t next_sample = 1;
    ms.clear();
    points = down = matched = iterations = 0;
    for (const PointCloud& frame : r.frames) {
      while (!filter.CanProcess(frame) && next_sample < r.samples.size()) filter.AddImu(r.samples[next_sample++]);
      if (!filter.CanProcess(frame)) break;
      const auto t0 = std::chrono::steady_clock::now();
      const LioFrameStats& s = filter.ProcessFrame(frame);
      const double dt = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
      if (std::getenv("BENCH_LIO_VERBOSE") != nullptr) {
        const size_t i = static_cast<size_t>(&frame - r.frames.data());
        std::printf("frame %lld t %.3f err %.4f m matched %d/%d it %d rms %.4f deg %.3f %.2f ms\n",
                    static_cast<long long>(frame.frame_index), s.time_s, (filter.state().p_W - r.p_WI_frame_end[i]).norm(),
                    s.points_matched, s.points_downsampled, s.iterations, s.residual_rms_m, s.degeneracy, dt);
      }
      if (frame.frame_index == r.frames.front().frame_index) continue;  // builds the map only
      ms.push_back(dt);
      points += s.points_in, down += s.points_downsampled, matched += s.points_matched, iterations += s.iterations;
    }
    double total = 0;
    for (double v : ms) total += v;
    state.SetIterationTime(total / 1e3);
    end_error = (filter.state().p_W - r.X_WI_end.translation()).norm();

  }
  const double n = static_cast<double>(std::max<size_t>(ms.size(), 1));
  state.counters["median_ms"] = Percentile(ms, 0.5);
  state.counters["p99_ms"] = Percentile(ms, 0.99);
  state.counters["max_ms"] = Percentile(ms, 1.0);
  state.counters["frames"] = static_cast<double>(ms.size());
  state.counters["points"] = points / n;
  state.counters["downsampled"] = down / n;
  state.counters["matched"] = matched / n;
  state.counters["iterations"] = iterations / n;
  state.counters["end_error_m"] = end_error;
}
BENCHMARK(BM_LioFrame)->UseManualTime()->Iterations(3)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace spinner::systems::estimators

BENCHMARK_MAIN();
