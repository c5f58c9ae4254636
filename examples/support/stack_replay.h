#pragma once
/// @file
/// StackReplay: a flight of the flight stack (diagrams/spinner/flight_stack.h) as the replay's
/// records (docs/replay.md), read from the stack's blocks' outputs and accessors after each
/// step and handed to a viewer::ReplayRecorder, which keeps the rates and feeds its sinks (the
/// replay folder's ReplayWriter, a live stream).
///
/// At each Sample(t, truth) (after a simulator step, or a tick of the loop):
/// @code
///   poses     (if due at t): truth (NaN without), the stack's estimate, the source's reference,
///             the velocity and body rates (true, else estimated), rotor speeds (true, else the
///             commanded rpm_cmd) in rad/s
///   horizon   when the NMPC's solve count changed (and due): Nmpc::GetPlannedStates' positions,
///             GetReferencePositions, at GetPlanTime; status 0 unless the solve fell back (then
///             NmpcStats::kStatus as u32)
///   frames    when the LIO mapped a new frame: its input PointCloud (the frame the LIO read, in
///             L) placed with the pose X_WL the LIO mapped it at (raw: no motion compensation)
///             and LioFilter::last_deskewed placed the same way (de-skewed), through FrameStride;
///             t = the frame's update time t_u, origin = X_WL's translation
///   lio_map   (if due) the LIO map's points that were not in an earlier record (a point is
///             known by its map leaf, the map keeping one point a leaf), when there are any
///   occupancy (if due) the onboard map's occupied voxels since the last record, added and
///             removed, when there are any
///   plans     when the planner's committed trajectory changed: plan_samples points evenly in
///             [its last segment's start (the splice time), its end]
/// @endcode
/// Sampling evaluates output ports and reads accessors only: it changes nothing in the flight.
/// The map layers copy the map (LIO: VoxelMap::CopyPoints; occupancy: OccupiedVoxels) once a
/// period; everything else is bounded by the rates and the point budget.

#include <cstdint>
#include <memory>
#include <unordered_set>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "spinner/diagrams/diagram.h"
#include "spinner/diagrams/spinner/flight_stack.h"
#include "spinner/physics/spinner_params.h"
#include "spinner/systems/sensors/lidar.h"
#include "spinner/viewer/replay_manifest.h"
#include "spinner/viewer/replay_recorder.h"

namespace spinner::examples {

/// The true state a simulation knows (none on hardware).
struct ReplayTruth {
  Eigen::Vector3d p_W = Eigen::Vector3d::Zero();
  Eigen::Quaterniond q_WB = Eigen::Quaterniond::Identity();
  Eigen::Vector3d v_W = Eigen::Vector3d::Zero();
  Eigen::Vector3d w_B = Eigen::Vector3d::Zero();
  Eigen::Vector3d rotor_rpm = Eigen::Vector3d::Zero();
};

/// The manifest's vehicle: the rotors' hubs and radius of `vehicle`, the LiDAR's nominal mount.
viewer::VehicleGeometry ReplayGeometry(const physics::SpinnerParams& vehicle, const systems::LidarParams& lidar);

class StackReplay {
 public:
  /// `stack` built in `diagram`, whose root context `root` must outlive this (as must the
  /// sinks). read_lio false: no frames and no lio_map even with the LIO -- for a LIO that runs
  /// on a worker thread (an execution group on the RealtimeExecutor), whose filter the
  /// sampling thread must not read while the worker updates it. @throws
  /// std::invalid_argument as viewer::ReplayRecorder.
  StackReplay(const viewer::ReplayParams& params, const systems::Diagram& diagram, const systems::Context& root,
              const diagrams::FlightStack& stack, std::vector<viewer::RecordSink*> sinks, bool read_lio = true);

  /// The layers this stack records (poses, horizon, and frames and lio_map with the LIO,
  /// occupancy with the onboard map, plans with the planner), for the manifest.
  std::vector<viewer::LayerSummary> Layers() const;

  /// See the file comment; `truth` null where it is not known.
  void Sample(double t, const ReplayTruth* truth);

  viewer::ReplayRecorder& recorder() { return recorder_; }
  const viewer::ReplayRecorder& recorder() const { return recorder_; }

 private:
  void SamplePose(double t, const ReplayTruth* truth);
  void SampleHorizon();
  void SampleFrame();
  void SampleLioMap(double t);
  void SampleOccupancy(double t);
  void SamplePlan(double t);

  viewer::ReplayRecorder recorder_;
  const diagrams::FlightStack& stack_;
  const systems::Context* nmpc_ = nullptr;
  const systems::Context* estimate_ = nullptr;
  const systems::Context* rpm_cmd_ = nullptr;
  const systems::Context* source_ = nullptr;
  const systems::Context* lio_ = nullptr;
  const systems::Context* map_ = nullptr;
  const systems::Context* planner_ = nullptr;
  double last_solves_ = 0.0, last_failures_ = 0.0;
  std::int64_t last_frame_ = -1;
  const void* last_plan_ = nullptr;
  std::unordered_set<std::uint64_t> map_leaves_;
  std::unordered_set<std::uint64_t> occupied_;
  // Scratch, reused.
  std::vector<Eigen::Vector3f> map_points_;
  std::vector<int> stride_;
  viewer::FrameRecord frame_;
  viewer::HorizonRecord horizon_;
  viewer::MapRecord map_record_;
  viewer::OccupancyRecord occupancy_record_;
  viewer::PlanRecord plan_record_;
};

}  // namespace spinner::examples
