// OnboardMap in the loop: the simulated Mid-360 and its IMU on a body spinning at 9.3 rad/s
// through the room, the LIO, and the map built from the LIO's registered frames alone --
// checked against the room's true geometry, which the map never sees.
#include "spinner/systems/mapping/onboard_map.h"

#include <cmath>
#include <memory>

#include <gtest/gtest.h>

#include "spinner/diagrams/diagram_builder.h"
#include "spinner/diagrams/simulator/simulator.h"
#include "spinner/systems/estimators/lidar_inertial_odometry.h"
#include "spinner/systems/primitives/prescribed_spin.h"
#include "spinner/systems/sensors/imu.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/vehicle/body_state.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/lio_rig.h"
#include "tests/test_utilities/lio_room.h"

namespace spinner::systems::mapping {
namespace {

using estimators::LidarInertialOdometry;

struct MapRun {
  physics::Scene room = spinner::testing::MakeRoom();
  PrescribedSpinParams bp;
  std::unique_ptr<Diagram> diagram;
  const PrescribedSpin* body = nullptr;
  const LidarInertialOdometry* lio = nullptr;
  const OnboardMap* map = nullptr;
  std::unique_ptr<Simulator> sim;

  explicit MapRun(double t_end) {
    bp.p0_m = Eigen::Vector3d(2.0, 2.0, 1.2);
    bp.v0_m_s = Eigen::Vector3d(0.5, 0.3, 0.05);
    bp.yaw_rate_rad_s = 9.3;
    bp.yaw0_rad = 0.4;
    OnboardMapParams mp;
    mp.map.window_size_m = {20.0, 20.0, 6.0};
    DiagramBuilder builder;
    const spinner::testing::LioRig rig = spinner::testing::AddLioRig(&builder, room, bp, /*known_start=*/true);
    body = rig.body;
    lio = rig.lio;
    map = builder.AddNamedSystem<OnboardMap>("map", mp);
    builder.Connect(lio->get_registered_frame_output_port(), map->get_registered_frame_input_port());
    diagram = builder.Build();
    sim = std::make_unique<Simulator>(*diagram);
    sim->AdvanceTo(t_end);
  }
  const Context& map_context() const { return diagram->GetSubsystemContext(*map, sim->get_context()); }
  const Context& lio_context() const { return diagram->GetSubsystemContext(*lio, sim->get_context()); }
};

TEST(OnboardMapTest, BuildsTheRoomFromTheLiosFramesAlone) {
  const MapRun run(3.0);
  const Context& c = run.map_context();
  const Eigen::VectorXd status = run.map->get_status_output_port().Eval(c);
  const std::int64_t lio_frames = run.lio->filter(run.lio_context()).frames_processed();
  // Every frame the LIO mapped, inserted once (the last may still be on its way: one behind).
  EXPECT_GE(lio_frames, 27);
  EXPECT_GE(status[kMapFramesInserted], static_cast<double>(lio_frames - 1));
  EXPECT_LE(status[kMapFramesInserted], static_cast<double>(lio_frames));
  const OccupancyMapHandle& h = run.map->get_map_output_port().Eval<OccupancyMapHandle>(c);
  ASSERT_TRUE(h.map);
  EXPECT_EQ(h.map.get(), &run.map->map(c));
  EXPECT_EQ(h.version, h.map->version());
  EXPECT_EQ(static_cast<double>(h.version), status[kMapVersion]);
  EXPECT_EQ(run.map->get_map_output_port().Eval<OccupancyMapHandle>(c).map.get(), h.map.get());  // no copy

  // Occupied voxels lie on the room's surfaces: a voxel centre is within half a diagonal
  // (0.17 m at 0.2 m) of the surface that made it, plus the range noise and the estimate's
  // error; allow 0.3 m.
  const std::vector<VoxelKey> occupied = h.map->OccupiedVoxels();
  ASSERT_GT(occupied.size(), 2000u);
  int off = 0;
  for (const VoxelKey& k : occupied) off += spinner::testing::DistanceToRoom(h.map->CenterOf(k)) > 0.3;
  EXPECT_LT(off, static_cast<int>(occupied.size() / 100)) << off << " of " << occupied.size();
  // The space the sensor flew through is free: voxels 0.3 m beside its true positions over the
  // flight, where they are clear of the room's surfaces by 0.4 m (the prescribed path runs
  // through a pillar, which a kinematic body may).
  int free = 0, samples = 0;
  for (double t = 0.2; t <= 2.9; t += 0.05) {
    const Eigen::Vector3d q = run.body->CalcPose(t) * LidarParams{}.p_BS_m + Eigen::Vector3d(0.3, 0.0, 0.0);
    if (spinner::testing::DistanceToRoom(q) < 0.4) continue;
    free += h.map->At(q) == OccupancyMap::State::kFree;
    ++samples;
  }
  EXPECT_GE(samples, 12);
  EXPECT_GE(free, samples - 1) << free << " of " << samples;
  // Inside a pillar (never seen, behind its faces): unknown.
  EXPECT_EQ(h.map->At(Eigen::Vector3d(3.5, 3.0, 1.0)), OccupancyMap::State::kUnknown);
  // A wall is occupied where the sensor saw it (the south wall y = 0 in front of the start).
  int wall = 0;
  for (double x = 2.0; x <= 4.0; x += 0.2) wall += h.map->At(Eigen::Vector3d(x, 0.05, 1.2)) == OccupancyMap::State::kOccupied;
  EXPECT_GE(wall, 8);
  std::printf("onboard map after 3 s: %zu occupied voxels, %d off the room, %d/%d free along the path, %.2f ms "
              "last insert\n",
              occupied.size(), off, free, samples, status[kMapLastInsertMs]);
}

TEST(OnboardMapTest, RejectsBadParametersByName) {
  OnboardMapParams p;
  p.update_rate_hz = 0.0;
  EXPECT_MESSAGE(OnboardMap{p}, "OnboardMap: parameter update_rate_hz must be positive");
  p = OnboardMapParams{};
  p.map.resolution_m = -1.0;
  EXPECT_MESSAGE(OnboardMap{p}, "resolution_m");
}

}  // namespace
}  // namespace spinner::systems::mapping
