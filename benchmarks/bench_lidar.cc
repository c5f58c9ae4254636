// bench_lidar: the Lidar block's throughput in the forest, next to the bare
// Embree loop over the same rays, in the same run.
//
//   lidar  the full block under the Simulator: a PrescribedSpin body (1.5 m
//          above the terrain, tilted 15 deg, spinning at 9.3 rad/s) drives the
//          Lidar; every frame is cast (pattern, pose at each pulse's time,
//          rays, detection, noise, PointCloud fill) and its output port
//          evaluated once, as a consumer would.
//   bare   one rtcIntersect1 per ray over the same pulses' rays (origin and
//          direction from the same pattern and the analytic pose at each
//          pulse's time, precomputed into arrays), same t_far: the machine's
//          limit for this pattern.
// Both with 1 and 2 threads, interleaved (bare, lidar, bare, lidar, ...) so
// that other load on the machine hits both alike; the best of the
// repetitions is reported, with the median. Also the forest's generation and
// BVH build times and memory. Goal: lidar >= 90 % of bare.
//
// usage: bench_lidar [--seconds S] [--reps N] [--density D] [--json FILE]
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>
#include <vector>

#include <embree3/rtcore.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/physics/scene_embree_internal.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/systems/primitives/prescribed_spin.h"

namespace spinner {
namespace {

using Clock = std::chrono::steady_clock;

double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

struct Rays {
  std::vector<float> org, dir;
  int size() const { return static_cast<int>(org.size() / 3); }
};

// The bare loop: returns the number of hits (so nothing is optimized away).
long long BareLoop(RTCScene scene, const Rays& rays, int begin, int end, float t_far) {
  RTCIntersectContext context;
  rtcInitIntersectContext(&context);
  long long hits = 0;
  for (int i = begin; i < end; ++i) {
    RTCRayHit rh;
    rh.ray.org_x = rays.org[3 * static_cast<size_t>(i)];
    rh.ray.org_y = rays.org[3 * static_cast<size_t>(i) + 1];
    rh.ray.org_z = rays.org[3 * static_cast<size_t>(i) + 2];
    rh.ray.dir_x = rays.dir[3 * static_cast<size_t>(i)];
    rh.ray.dir_y = rays.dir[3 * static_cast<size_t>(i) + 1];
    rh.ray.dir_z = rays.dir[3 * static_cast<size_t>(i) + 2];
    rh.ray.tnear = 0.0f;
    rh.ray.tfar = t_far;
    rh.ray.time = 0.0f;
    rh.ray.mask = 0xFFFFFFFFu;
    rh.ray.id = 0;
    rh.ray.flags = 0;
    rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
    rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
    rtcIntersect1(scene, &context, &rh);
    hits += rh.hit.geomID != RTC_INVALID_GEOMETRY_ID;
  }
  return hits;
}

double TimeBare(RTCScene scene, const Rays& rays, int threads, float t_far, long long* hits) {
  const auto t0 = Clock::now();
  if (threads == 1) {
    *hits = BareLoop(scene, rays, 0, rays.size(), t_far);
  } else {
    std::vector<long long> h(static_cast<size_t>(threads), 0);
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) {
      const int b = static_cast<int>(static_cast<long long>(rays.size()) * t / threads);
      const int e = static_cast<int>(static_cast<long long>(rays.size()) * (t + 1) / threads);
      pool.emplace_back([&, t, b, e] { h[static_cast<size_t>(t)] = BareLoop(scene, rays, b, e, t_far); });
    }
    for (std::thread& th : pool) th.join();
    *hits = 0;
    for (long long x : h) *hits += x;
  }
  return Seconds(t0, Clock::now());
}

struct LidarRun {
  double wall_s;
  long long returns;
};

LidarRun TimeLidar(const physics::Scene& scene, const systems::PrescribedSpinParams& body_params,
                   systems::LidarParams lp, int threads, int frames) {
  lp.num_threads = threads;
  systems::DiagramBuilder builder;
  auto* body = builder.AddNamedSystem<systems::PrescribedSpin>("body", body_params);
  auto* lidar = builder.AddNamedSystem<systems::Lidar>("lidar", scene, lp);
  builder.Connect(body->get_pose_output_port(), lidar->get_pose_input_port());
  auto diagram = builder.Build();
  systems::Simulator sim(*diagram);
  sim.Initialize();
  const systems::Context& lc = diagram->GetSubsystemContext(*lidar, sim.get_context());
  // Two frames of warm-up (the first frames allocate their buffers), then frames
  // 2 .. 2 + frames - 1, whose rays the bare loop casts.
  auto frame = [&](int k) {
    sim.AdvanceTo(k * lidar->frame_period_s());
    sim.AdvancePendingEvents();
    return lidar->get_point_cloud_output_port().Eval<systems::PointCloud>(lc).size();
  };
  frame(1);
  frame(2);
  long long returns = 0;
  const auto t0 = Clock::now();
  for (int k = 3; k < 3 + frames; ++k) returns += frame(k);
  return {Seconds(t0, Clock::now()), returns};
}

double Median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

int Main(int argc, char** argv) {
  double seconds = 2.0, density = 0.2;
  int reps = 5;
  std::string json;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> std::string {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "bench_lidar: error: %s needs a value\n", a.c_str());
        std::exit(2);
      }
      return argv[++i];
    };
    if (a == "--seconds") {
      seconds = std::atof(value().c_str());
    } else if (a == "--reps") {
      reps = std::atoi(value().c_str());
    } else if (a == "--density") {
      density = std::atof(value().c_str());
    } else if (a == "--json") {
      json = value();
    } else {
      std::fprintf(stderr, "bench_lidar: error: unknown option '%s'\n"
                           "usage: bench_lidar [--seconds S] [--reps N] [--density D] [--json FILE]\n",
                   a.c_str());
      return 2;
    }
  }
  if (!(seconds > 0.0) || reps < 1 || !(density >= 0.0)) {
    std::fprintf(stderr, "bench_lidar: error: --seconds and --reps must be positive, --density >= 0\n");
    return 2;
  }

  // --- The forest: generation, BVH build, memory. ---
  physics::ForestOptions forest;
  forest.size_x_m = forest.size_y_m = 100.0;
  forest.density_trees_per_m2 = density;
  forest.clearing_radius_m = 2.0;
  forest.clear_x_m = forest.clear_y_m = 50.0;
  double gen_s = 1e9, build_s = 1e9;
  physics::Scene scene;
  for (int r = 0; r < 3; ++r) {
    const auto t0 = Clock::now();
    std::vector<physics::TriangleMesh> meshes = physics::MakeForestMeshes(forest);
    const auto t1 = Clock::now();
    physics::Scene s;
    for (physics::TriangleMesh& m : meshes) s.AddMesh(std::move(m));
    s.Commit();
    gen_s = std::min(gen_s, Seconds(t0, t1));
    build_s = std::min(build_s, s.stats().build_time_s);
    scene = std::move(s);
  }
  const physics::SceneStats& st = scene.stats();

  systems::PrescribedSpinParams body;
  body.p0_m = Eigen::Vector3d(50.0, 50.0, physics::ForestTerrainHeight(forest, 50.0, 50.0) + 1.5);
  body.yaw_rate_rad_s = 9.3;
  const systems::LidarParams lp;  // the Mid-360 defaults, tilted 15 deg
  const systems::Lidar model(scene, lp);
  const int frames = std::max(1, static_cast<int>(std::lround(seconds * lp.frame_rate_hz)));
  const long long pulses = static_cast<long long>(frames) * model.pulses_per_frame();

  // --- The same rays, precomputed (double precision pose at each pulse's time). ---
  Rays rays;
  rays.org.resize(3 * static_cast<size_t>(pulses));
  rays.dir.resize(3 * static_cast<size_t>(pulses));
  const systems::PrescribedSpin spin(body);
  const Eigen::Isometry3d X_BS = model.X_BS();
  // Pulses of frames 2 .. 2 + frames - 1: the ones TimeLidar times (after two frames of warm-up).
  const long long first = 2LL * model.pulses_per_frame();
  std::vector<Eigen::Vector3f> beams;
  model.CalcBeamDirections(first, static_cast<int>(pulses), &beams);
  for (long long n = 0; n < pulses; ++n) {
    const double t = static_cast<double>(first + n) / lp.points_per_second;
    const Eigen::Isometry3d X_WS = spin.CalcPose(t) * X_BS;
    const Eigen::Vector3d d = X_WS.linear() * beams[static_cast<size_t>(n)].cast<double>().normalized();
    for (int k = 0; k < 3; ++k) {
      rays.org[3 * static_cast<size_t>(n) + static_cast<size_t>(k)] = static_cast<float>(X_WS.translation()[k]);
      rays.dir[3 * static_cast<size_t>(n) + static_cast<size_t>(k)] = static_cast<float>(d[k]);
    }
  }
  const RTCScene embree = physics::GetEmbreeScene(scene);
  const float t_far = static_cast<float>(model.max_detection_range_m());

  std::printf("bench_lidar: forest %.0f x %.0f m, %d trees, %lld triangles; %d frames (%lld pulses) per run, "
              "%d repetitions\n",
              forest.size_x_m, forest.size_y_m, physics::ForestTreeCount(forest),
              static_cast<long long>(st.num_triangles), frames, pulses, reps);
  std::printf("  scene: generation %.1f ms, BVH build %.1f ms; Embree holds %.1f MB (peak %.1f MB), meshes %.1f MB\n",
              gen_s * 1e3, build_s * 1e3, st.embree_bytes / 1e6, st.embree_peak_bytes / 1e6, st.mesh_bytes / 1e6);

  struct Row {
    int threads;
    std::vector<double> bare, lidar;
    long long hits = 0, returns = 0;
  };
  std::vector<Row> rows = {{1, {}, {}}, {2, {}, {}}};
  // Warm up (page faults, caches, the first frames' allocations).
  long long warm = 0;
  TimeBare(embree, rays, 1, t_far, &warm);
  TimeLidar(scene, body, lp, 1, std::min(frames, 3));
  for (int r = 0; r < reps; ++r) {
    for (Row& row : rows) {
      row.bare.push_back(pulses / TimeBare(embree, rays, row.threads, t_far, &row.hits));
      const LidarRun run = TimeLidar(scene, body, lp, row.threads, frames);
      row.lidar.push_back(pulses / run.wall_s);
      row.returns = run.returns;
    }
  }
  std::printf("  %-8s %16s %16s %8s %12s %10s %10s\n", "threads", "bare rays/s", "lidar pulses/s", "ratio",
              "x real time", "hits %", "returns %");
  std::string json_rows;
  for (const Row& row : rows) {
    const double bare = *std::max_element(row.bare.begin(), row.bare.end());
    const double lidar = *std::max_element(row.lidar.begin(), row.lidar.end());
    const double ratio = lidar / bare, ratio_median = Median(row.lidar) / Median(row.bare);
    std::printf("  %-8d %16.0f %16.0f %7.1f%% %12.1f %9.1f%% %9.1f%%   (medians %.0f / %.0f = %.1f%%)\n",
                row.threads, bare, lidar, 100 * ratio, lidar / lp.points_per_second, 100.0 * row.hits / pulses,
                100.0 * row.returns / pulses, Median(row.bare), Median(row.lidar), 100 * ratio_median);
    char buf[512];
    std::snprintf(buf, sizeof(buf),
                  "%s{\"threads\": %d, \"bare_rays_per_s\": %.0f, \"lidar_pulses_per_s\": %.0f, \"ratio\": %.4f, "
                  "\"ratio_of_medians\": %.4f, \"real_time_factor\": %.2f, \"hit_fraction\": %.4f, "
                  "\"return_fraction\": %.4f}",
                  json_rows.empty() ? "" : ", ", row.threads, bare, lidar, ratio, ratio_median,
                  lidar / lp.points_per_second, static_cast<double>(row.hits) / pulses,
                  static_cast<double>(row.returns) / pulses);
    json_rows += buf;
  }
  if (!json.empty()) {
    std::ofstream f(json);
    f << "{\"triangles\": " << st.num_triangles << ", \"trees\": " << physics::ForestTreeCount(forest)
      << ", \"generation_s\": " << gen_s << ", \"build_s\": " << build_s << ", \"embree_bytes\": " << st.embree_bytes
      << ", \"embree_peak_bytes\": " << st.embree_peak_bytes << ", \"mesh_bytes\": " << st.mesh_bytes
      << ", \"pulses_per_run\": " << pulses << ", \"runs\": [" << json_rows << "]}\n";
    if (!f) {
      std::fprintf(stderr, "bench_lidar: error: cannot write %s\n", json.c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace
}  // namespace spinner

int main(int argc, char** argv) { return spinner::Main(argc, argv); }
