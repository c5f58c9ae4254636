// MapCoverage against independent truths in the LIO's box room (tests/test_utilities/lio_room.h):
// a straight level path down the room's middle, an OccupancyMap filled from points sampled on the
// boxes' faces (one frame: every voxel with a return is occupied, a hit winning over the misses of
// rays through it), the surface voxels counted by brute force with the boxes' exact distances
// (DistanceToRoom, not SceneClearance) and the corridor as the swept stadium.

#include "examples/support/map_coverage.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <limits>
#include <memory>
#include <numeric>
#include <string>
#include <unordered_set>
#include <vector>

#include "examples/support/flight_config.h"
#include "examples/support/simulated_flight.h"
#include "spinner/physics/scene_generators.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/planning/minco_trajectory.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/lio_room.h"

namespace spinner::examples {
namespace {

using Eigen::Vector3d;
using systems::mapping::KeyOf;
using systems::mapping::OccupancyMap;
using systems::mapping::OccupancyMapParams;
using systems::mapping::VoxelKey;

constexpr double kRes = 0.2;
// Off the voxel grid, so that no centre sits on the corridor's bounds: centres' |dy| are
// 0.05, 0.15, ..., 2.95 and their z 0.5 ... 2.3 (|z - 1.45| <= 1).
const Vector3d kA(2.03, 4.95, 1.45), kB(11.97, 4.95, 1.45);

struct KeyHash {
  std::size_t operator()(const VoxelKey& k) const {
    return (static_cast<std::size_t>(static_cast<unsigned>(k.x)) * 73856093u) ^
           (static_cast<std::size_t>(static_cast<unsigned>(k.y)) * 19349669u) ^
           (static_cast<std::size_t>(static_cast<unsigned>(k.z)) * 83492791u);
  }
};
using KeySet = std::unordered_set<VoxelKey, KeyHash>;

/// The path a -> b sampled every 0.03 m (as Record() at 0.02 s and 1.5 m/s).
std::vector<Vector3d> Path(const Vector3d& a, const Vector3d& b) {
  std::vector<Vector3d> path;
  const int n = static_cast<int>(std::ceil((b - a).norm() / 0.03));
  for (int i = 0; i <= n; ++i) path.push_back(a + (b - a) * (static_cast<double>(i) / n));
  return path;
}

/// Points on every face of the room's boxes, 0.05 m apart (cell centres of each face).
std::vector<Eigen::Vector3f> SurfacePoints(const std::function<bool(const Vector3d&)>& keep) {
  std::vector<Eigen::Vector3f> points;
  constexpr double h = 0.05;
  for (const auto& [lo, hi] : testing::RoomBoxes()) {
    for (int axis = 0; axis < 3; ++axis) {
      const int u = (axis + 1) % 3, v = (axis + 2) % 3;
      for (const double w : {lo[axis], hi[axis]}) {
        for (double a = lo[u] + h / 2; a < hi[u]; a += h) {
          for (double b = lo[v] + h / 2; b < hi[v]; b += h) {
            Vector3d p;
            p[axis] = w, p[u] = a, p[v] = b;
            if (keep(p)) points.push_back(p.cast<float>());
          }
        }
      }
    }
  }
  return points;
}

OccupancyMap FilledMap(const std::function<bool(const Vector3d&)>& keep, const OccupancyMapParams& params = {}) {
  OccupancyMap map(params);
  map.InsertFrame(Vector3d(7.0, 5.0, 1.5), SurfacePoints(keep));
  return map;
}

/// The corridor's surface voxels by brute force: centres within 3 m of the segment a b
/// horizontally and 1 m of its height, nearer than s = 0.1 sqrt(3) to a box face. `sure` are
/// those nearer by more than 1e-6 (a centre at a box's corner is exactly s away, which the
/// scene's float vertices decide), `ambiguous` the others within 1e-6.
struct Truth {
  std::vector<VoxelKey> sure, ambiguous;
};
Truth BruteSurface(const OccupancyMap& map, bool in_window_only) {
  Truth t;
  const double s = 0.5 * kRes * std::sqrt(3.0);
  for (int x = -20; x <= 80; ++x) {
    for (int y = -5; y <= 55; ++y) {
      for (int z = -5; z <= 20; ++z) {
        const VoxelKey k{x, y, z};
        if (in_window_only && !map.InWindow(k)) continue;
        const Vector3d c = map.CenterOf(k);
        const double u = std::clamp((c.x() - kA.x()) / (kB.x() - kA.x()), 0.0, 1.0);
        const Vector3d q = kA + u * (kB - kA);
        if ((c - q).head<2>().norm() > 3.0 || std::abs(c.z() - q.z()) > 1.0) continue;
        const double d = testing::DistanceToRoom(c);
        if (d < s - 1e-6) {
          t.sure.push_back(k);
        } else if (d < s + 1e-6) {
          t.ambiguous.push_back(k);
        }
      }
    }
  }
  return t;
}

/// Whether a voxel with a return lies in k's 3 x 3 x 3 block.
bool HitNear(const KeySet& hits, const VoxelKey& k) {
  for (int dx = -1; dx <= 1; ++dx) {
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dz = -1; dz <= 1; ++dz) {
        if (hits.count(VoxelKey{k.x + dx, k.y + dy, k.z + dz}) > 0) return true;
      }
    }
  }
  return false;
}

class MapCoverageTest : public ::testing::Test {
 protected:
  MapCoverageTest() : scene_(testing::MakeRoom()) {}
  physics::Scene scene_;
};

TEST_F(MapCoverageTest, FullCoverageWhenEverySurfaceIsInserted) {
  const OccupancyMap map = FilledMap([](const Vector3d&) { return true; });
  MapCoverage coverage(scene_);
  coverage.Observe(map, Path(kA, kB));
  const Truth truth = BruteSurface(map, false);
  ASSERT_GT(truth.sure.size(), 500u);
  EXPECT_GE(coverage.surface_voxels(), static_cast<long long>(truth.sure.size()));
  EXPECT_LE(coverage.surface_voxels(), static_cast<long long>(truth.sure.size() + truth.ambiguous.size()));
  EXPECT_DOUBLE_EQ(coverage.surface_distance_m(), 0.1 * std::sqrt(3.0));
  // Every surface voxel's nearest face point lies in its block, and a return lies within
  // 0.036 m of that point: all are caught.
  EXPECT_GT(coverage.fraction(), 0.95);
  EXPECT_EQ(coverage.caught_voxels(), coverage.surface_voxels());
  // The same path again decides nothing new.
  const long long decided = coverage.decided_voxels();
  coverage.Observe(map, Path(kB, kA));
  EXPECT_EQ(coverage.decided_voxels(), decided);
  EXPECT_EQ(coverage.caught_voxels(), coverage.surface_voxels());

  // Without the neighbours: the returns on the far wall x = 14 land in the voxel beyond it
  // (key 70), whose neighbour inside (key 69) is a surface voxel but not occupied itself.
  MapCoverageParams own;
  own.count_neighbours = false;
  MapCoverage strict(scene_, own);
  strict.Observe(map, Path(kA, kB));
  EXPECT_EQ(strict.surface_voxels(), coverage.surface_voxels());
  EXPECT_LT(strict.fraction(), coverage.fraction());
  EXPECT_GT(strict.fraction(), 0.3);
}

TEST_F(MapCoverageTest, AboutHalfWhenOnlyOneHalfOfTheRoomIsInserted) {
  const auto left = [](const Vector3d& p) { return p.x() < 7.0; };
  const OccupancyMap map = FilledMap(left);
  MapCoverage coverage(scene_);
  coverage.Observe(map, Path(kA, kB));
  // The expectation from the returns alone: a surface voxel is caught iff a voxel with a
  // return lies in its block.
  KeySet hits;
  for (const Eigen::Vector3f& p : SurfacePoints(left)) hits.insert(KeyOf(p.cast<double>(), kRes));
  const Truth truth = BruteSurface(map, false);
  long long expected = 0;
  for (const VoxelKey& k : truth.sure) expected += HitNear(hits, k) ? 1 : 0;
  const double expected_fraction = static_cast<double>(expected) / static_cast<double>(truth.sure.size());
  // The ambiguous corner voxels (a handful at the crate) move the fraction by at most their
  // share.
  const double slack = static_cast<double>(truth.ambiguous.size()) / static_cast<double>(truth.sure.size());
  EXPECT_NEAR(coverage.fraction(), expected_fraction, slack + 1e-12);
  // About half: the path and its corridor are symmetric about x = 7, and so nearly is what
  // they hold -- an end wall and three pillars each side; the left has the crate's corner
  // and its pillars sit 0.3 m nearer the cut, the cut runs through one pillar and along
  // another's face, and one layer of voxels past it is caught through the neighbours:
  // together well within 0.1 of a half.
  EXPECT_NEAR(coverage.fraction(), 0.5, 0.1);
}

TEST_F(MapCoverageTest, ZeroForAnEmptyMap) {
  const OccupancyMap map;
  MapCoverage coverage(scene_);
  EXPECT_EQ(coverage.fraction(), 0.0);  // nothing seen yet
  coverage.Observe(map, Path(kA, kB));
  EXPECT_GT(coverage.surface_voxels(), 500);
  EXPECT_EQ(coverage.caught_voxels(), 0);
  EXPECT_EQ(coverage.fraction(), 0.0);
}

TEST_F(MapCoverageTest, KeysOutsideTheWindowAreLeftForLater) {
  // A window 8 x 12 x 6 m around (3, 5, 1.5): x keys -5 .. 34, x from -1 m to 7 m; all of y and z.
  OccupancyMapParams params;
  params.window_size_m = {8.0, 12.0, 6.0};
  OccupancyMap map(params);
  map.Recenter(Vector3d(3.0, 5.0, 1.5));
  map.InsertFrame(Vector3d(3.0, 5.0, 1.5), SurfacePoints([](const Vector3d&) { return true; }));
  MapCoverage coverage(scene_);
  coverage.Observe(map, Path(kA, kB));
  const Truth inside = BruteSurface(map, true), all = BruteSurface(map, false);
  ASSERT_LT(inside.sure.size() + inside.ambiguous.size(), all.sure.size());
  EXPECT_GE(coverage.surface_voxels(), static_cast<long long>(inside.sure.size()));
  EXPECT_LE(coverage.surface_voxels(), static_cast<long long>(inside.sure.size() + inside.ambiguous.size()));
  // Caught: those with a return in their block inside the window (not those by the window's
  // edge x = 7 m whose returns fell beyond it).
  KeySet hits;
  for (const Eigen::Vector3f& p : SurfacePoints([](const Vector3d&) { return true; })) {
    const VoxelKey k = KeyOf(p.cast<double>(), kRes);
    if (map.InWindow(k)) hits.insert(k);
  }
  long long expected = 0;
  for (const VoxelKey& k : inside.sure) expected += HitNear(hits, k) ? 1 : 0;
  EXPECT_GE(coverage.caught_voxels(), expected);
  EXPECT_LE(coverage.caught_voxels(), expected + static_cast<long long>(inside.ambiguous.size()));
  EXPECT_LT(coverage.caught_voxels(), coverage.surface_voxels());

  // The window moves over the rest of the room (which it has not scanned): the same path now
  // counts the remaining surface voxels, uncaught.
  const long long caught = coverage.caught_voxels();
  map.Recenter(Vector3d(11.0, 5.0, 1.5));
  coverage.Observe(map, Path(kB, kA));
  EXPECT_GE(coverage.surface_voxels(), static_cast<long long>(all.sure.size()));
  EXPECT_LE(coverage.surface_voxels(), static_cast<long long>(all.sure.size() + all.ambiguous.size()));
  EXPECT_EQ(coverage.caught_voxels(), caught);
}

TEST_F(MapCoverageTest, CaughtVoxelsStayCaughtAndPendingOnesAreCaughtLater) {
  OccupancyMap map;
  MapCoverage coverage(scene_);
  coverage.Observe(map, Path(kA, kB));  // nothing mapped yet
  const long long surface = coverage.surface_voxels();
  EXPECT_EQ(coverage.caught_voxels(), 0);
  // The map catches them while they are in the window: an Observe with no new path counts them.
  map.InsertFrame(Vector3d(7.0, 5.0, 1.5), SurfacePoints([](const Vector3d&) { return true; }));
  coverage.Observe(map, {});
  EXPECT_EQ(coverage.surface_voxels(), surface);
  EXPECT_EQ(coverage.caught_voxels(), surface);
  // The window moves far away (everything forgotten) and back: nothing is lost or re-counted.
  map.Recenter(Vector3d(1000.0, 0.0, 0.0));
  coverage.Observe(map, Path(kA, kB));
  map.Recenter(Vector3d::Zero());
  coverage.Observe(map, Path(kB, kA));
  EXPECT_EQ(coverage.surface_voxels(), surface);
  EXPECT_EQ(coverage.caught_voxels(), surface);
  EXPECT_EQ(coverage.fraction(), 1.0);
}

TEST_F(MapCoverageTest, TheCorridorFollowsThePathAcrossCalls) {
  // The path in pieces, each Observe given only its new samples, covers what the whole does.
  const OccupancyMap map = FilledMap([](const Vector3d&) { return true; });
  MapCoverage whole(scene_), pieces(scene_);
  whole.Observe(map, Path(kA, kB));
  const std::vector<Vector3d> path = Path(kA, kB);
  for (std::size_t i = 0; i < path.size(); i += 37) {
    pieces.Observe(map, std::vector<Vector3d>(path.begin() + i, path.begin() + std::min(i + 37, path.size())));
  }
  EXPECT_EQ(pieces.surface_voxels(), whole.surface_voxels());
  EXPECT_EQ(pieces.decided_voxels(), whole.decided_voxels());
}

TEST_F(MapCoverageTest, RefusesBadParametersAndInputs) {
  MapCoverageParams p;
  p.corridor_radius_m = 0.0;
  EXPECT_MESSAGE(MapCoverage(scene_, p), "corridor_radius_m");
  p = {};
  p.band_m = -1.0;
  EXPECT_MESSAGE(MapCoverage(scene_, p), "band_m");
  p = {};
  p.surface_distance_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_MESSAGE(MapCoverage(scene_, p), "surface_distance_m");
  physics::Scene uncommitted;
  EXPECT_MESSAGE(MapCoverage{uncommitted}, "not committed");

  MapCoverage coverage(scene_);
  const OccupancyMap map;
  EXPECT_MESSAGE(coverage.Observe(map, {kA, Vector3d(std::nan(""), 0, 0)}), "path_since_last[1]");
  coverage.Observe(map, {kA});
  OccupancyMapParams coarse;
  coarse.resolution_m = 0.4;
  EXPECT_MESSAGE(coverage.Observe(OccupancyMap(coarse), {kB}), "resolution");
  // An explicit surface distance is used as given.
  p = {};
  p.surface_distance_m = 0.3;
  MapCoverage wide(scene_, p);
  wide.Observe(map, {kA});
  EXPECT_EQ(wide.surface_distance_m(), 0.3);
}

// The hook: a flight in the garage's south aisle on the stack's LIO and onboard map, its map's
// coverage observed every second of simulated time from Record().
TEST(SimulatedFlightMapCoverage, ObservesTheOnboardMapEveryPeriodAlongTheTruePath) {
  study::Config config = study::Config::FromDefaults(std::string(physics::DefaultSpinnerYaml()) +
                                                     FlightConfigYaml("lio", false));
  // No timing in tests: a loaded machine must not turn a slow solve into a fallback.
  config.Set("controller.nmpc.max_solve_time_s", "1.0");
  const physics::Scene garage = physics::MakeGarage(physics::GarageOptions{});
  FlightSetup setup;
  setup.flight.vehicle = physics::LoadSpinnerParams(config.Sub("spinner"));
  setup.flight.stack = LoadFlightStackParams(config, setup.flight.vehicle);
  setup.flight.state = LoadStateSensorParams(config);
  diagrams::SimulatedVehicleParams sensors;
  LoadSimulatedSensors(config, &sensors);
  setup.flight.imu = sensors.imu;
  setup.flight.lidar_imu = sensors.lidar_imu;
  setup.flight.lidar = sensors.lidar;
  systems::planning::MincoTrajectoryOptions minco;
  minco.start_time_s = 1.0;
  minco.time_allocation.max_velocity_m_s = 0.8;
  minco.time_allocation.max_acceleration_m_s2 = 0.6;
  Eigen::Matrix3Xd waypoints(3, 2);
  waypoints << 14.6, 22.0, 7.5, 7.5, 1.4, 1.4;
  setup.trajectory = systems::planning::MakeMincoTrajectory(waypoints, minco);
  setup.start_m = waypoints.col(0);
  setup.scene = &garage;
  {
    // Without the onboard map there is nothing to observe.
    SimulatedFlight no_map(setup);
    no_map.EnableMapCoverage(garage);
    EXPECT_FALSE(no_map.map_coverage().has_value());
    EXPECT_EQ(no_map.map_coverage_recorder(), nullptr);
    EXPECT_EQ(no_map.map_coverage_surface_voxels(), 0);
  }
  setup.flight.stack.use_onboard_map = true;
  SimulatedFlight flight(setup);
  EXPECT_FALSE(flight.map_coverage().has_value());
  EXPECT_MESSAGE(flight.EnableMapCoverage(garage, 0.0), "period_s");
  flight.EnableMapCoverage(garage, 1.0);
  ASSERT_TRUE(flight.map_coverage().has_value());
  EXPECT_EQ(*flight.map_coverage(), 0.0);
  constexpr double kEnd = 5.0;
  flight.FlySampled(kEnd, 0.02);
  flight.Finish();
  // Observed at t = 1, 2, ..., 5 s; the last Record() was one of them, so Finish() has none left.
  EXPECT_EQ(flight.map_coverage_ms().size(), 5u);
  ASSERT_TRUE(flight.map_coverage().has_value());
  const MapCoverage& recorder = *flight.map_coverage_recorder();
  EXPECT_GT(recorder.surface_voxels(), 100);
  EXPECT_GT(recorder.caught_voxels(), 0);
  EXPECT_LE(recorder.caught_voxels(), recorder.surface_voxels());
  EXPECT_EQ(flight.map_coverage_surface_voxels(), recorder.surface_voxels());
  EXPECT_EQ(flight.map_coverage_caught_voxels(), recorder.caught_voxels());
  EXPECT_GT(*flight.map_coverage(), 0.0);
  const std::vector<double>& ms = flight.map_coverage_ms();
  const FlightTrace& trace = flight.trace();
  double path_m = 0.0;
  for (std::size_t k = 1; k < trace.t.size(); ++k) {
    path_m += std::hypot(trace.true_x[k] - trace.true_x[k - 1], trace.true_y[k] - trace.true_y[k - 1]);
  }
  std::printf("garage aisle, %.0f s (%.1f m): map coverage %.3f (%lld of %lld surface voxels, %lld decided); "
              "Observe mean %.2f ms, max %.2f ms over %zu calls\n",
              kEnd, path_m, *flight.map_coverage(),
              recorder.caught_voxels(), recorder.surface_voxels(), recorder.decided_voxels(),
              std::accumulate(ms.begin(), ms.end(), 0.0) / static_cast<double>(ms.size()),
              *std::max_element(ms.begin(), ms.end()), ms.size());
}

}  // namespace
}  // namespace spinner::examples
