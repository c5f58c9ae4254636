#include "examples/support/stack_replay.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <utility>

#include "spinner/systems/controllers/nmpc.h"
#include "spinner/systems/estimators/lidar_inertial_odometry.h"
#include "spinner/systems/mapping/onboard_map.h"
#include "spinner/systems/planning/local_planner.h"
#include "spinner/systems/planning/spliced_trajectory.h"
#include "spinner/systems/planning/trajectory_source.h"
#include "spinner/systems/sensors/point_cloud.h"

namespace spinner::examples {
namespace {

constexpr double kRpmToRadS = 2.0 * 3.14159265358979323846 / 60.0;

// A voxel or leaf key (21 bits a signed axis) as one integer.
std::uint64_t PackKey(long long x, long long y, long long z) {
  const auto u = [](long long v) { return static_cast<std::uint64_t>(v + (1LL << 20)) & ((1ULL << 21) - 1); };
  return u(x) | (u(y) << 21) | (u(z) << 42);
}

Eigen::Vector3f F(const Eigen::Vector3d& v) { return v.cast<float>(); }

}  // namespace

viewer::VehicleGeometry ReplayGeometry(const physics::SpinnerParams& vehicle, const systems::LidarParams& lidar) {
  viewer::VehicleGeometry g;
  g.rotors = static_cast<int>(vehicle.rotor_xy_m.size());
  double arm = 0.0;
  for (const Eigen::Vector2d& xy : vehicle.rotor_xy_m) {
    arm += xy.norm() / static_cast<double>(vehicle.rotor_xy_m.size());
    double a = std::atan2(xy.y(), xy.x());
    if (a < 0.0) a += 2.0 * 3.14159265358979323846;
    g.rotor_angles_rad.push_back(a);
  }
  g.arm_length_m = arm;
  g.rotor_radius_m = vehicle.rotor_radius_m;
  g.lidar_position_B = lidar.p_BS_m;
  const Eigen::Quaterniond q = lidar.q_BS.normalized();
  g.lidar_quaternion_B = {q.w(), q.x(), q.y(), q.z()};
  return g;
}

StackReplay::StackReplay(const viewer::ReplayParams& params, const systems::Diagram& diagram,
                         const systems::Context& root, const diagrams::FlightStack& stack,
                         std::vector<viewer::RecordSink*> sinks, bool read_lio)
    : recorder_(params, std::move(sinks)), stack_(stack) {
  nmpc_ = &diagram.GetSubsystemContext(*stack.nmpc, root);
  estimate_ = &diagram.GetSubsystemContext(stack.estimate->get_system(), root);
  rpm_cmd_ = &diagram.GetSubsystemContext(stack.rpm_cmd->get_system(), root);
  source_ = &diagram.GetSubsystemContext(*stack.trajectory, root);
  if (stack.lio != nullptr && read_lio) lio_ = &diagram.GetSubsystemContext(*stack.lio, root);
  if (stack.onboard_map != nullptr) map_ = &diagram.GetSubsystemContext(*stack.onboard_map, root);
  if (stack.planner != nullptr) planner_ = &diagram.GetSubsystemContext(*stack.planner, root);
}

std::vector<viewer::LayerSummary> StackReplay::Layers() const {
  using viewer::Layer;
  std::vector<viewer::LayerSummary> layers{{Layer::kPoses}, {Layer::kHorizon}};
  if (lio_ != nullptr) {
    layers.push_back({Layer::kFrames, 0, 0, recorder_.params().frame_points});
    layers.push_back({Layer::kLioMap});
  }
  if (map_ != nullptr) layers.push_back({Layer::kOccupancy});
  if (planner_ != nullptr) layers.push_back({Layer::kPlans});
  return layers;
}

void StackReplay::Sample(double t, const ReplayTruth* truth) {
  SamplePose(t, truth);
  SampleHorizon();
  if (lio_ != nullptr) {
    SampleFrame();
    SampleLioMap(t);
  }
  if (map_ != nullptr) SampleOccupancy(t);
  if (planner_ != nullptr) SamplePlan(t);
}

void StackReplay::SamplePose(double t, const ReplayTruth* truth) {
  if (!recorder_.Due(viewer::Layer::kPoses, t)) return;
  viewer::PoseRecord r;
  r.t = t;
  const Eigen::VectorXd& est = stack_.estimate->Eval(*estimate_);
  r.est_p = F(est.segment<3>(0));
  r.est_q = est.segment<4>(3).cast<float>();
  r.ref_p = F(stack_.trajectory->get_reference_output_port().Eval(*source_).head<3>());
  if (truth != nullptr) {
    r.true_p = F(truth->p_W);
    const Eigen::Quaterniond q = truth->q_WB.normalized();
    r.true_q = Eigen::Vector4f(static_cast<float>(q.w()), static_cast<float>(q.x()), static_cast<float>(q.y()),
                               static_cast<float>(q.z()));
    r.v_W = F(truth->v_W);
    r.omega_B = F(truth->w_B);
    r.rotor_rad_s = F(kRpmToRadS * truth->rotor_rpm);
  } else {
    r.v_W = F(est.segment<3>(7));
    r.omega_B = F(est.segment<3>(10));
    r.rotor_rad_s = F(kRpmToRadS * stack_.rpm_cmd->Eval(*rpm_cmd_).head<3>());
  }
  recorder_.RecordPose(r);
}

void StackReplay::SampleHorizon() {
  const Eigen::VectorXd& s = stack_.nmpc->get_stats_output_port().Eval(*nmpc_);
  if (s[systems::NmpcStats::kSolves] == last_solves_) return;
  last_solves_ = s[systems::NmpcStats::kSolves];
  const bool fell_back = s[systems::NmpcStats::kFailures] > last_failures_;
  last_failures_ = s[systems::NmpcStats::kFailures];
  const double t = stack_.nmpc->GetPlanTime(*nmpc_);
  if (!std::isfinite(t) || !recorder_.Due(viewer::Layer::kHorizon, t)) return;
  const auto states = stack_.nmpc->GetPlannedStates(*nmpc_);
  const auto refs = stack_.nmpc->GetReferencePositions(*nmpc_);
  if (states.empty() || refs.size() != states.size()) return;
  horizon_.t = t;
  horizon_.solve_ms = static_cast<float>(s[systems::NmpcStats::kSolveMs]);
  horizon_.status = fell_back ? static_cast<std::uint32_t>(static_cast<std::int32_t>(s[systems::NmpcStats::kStatus])) : 0u;
  horizon_.p.resize(states.size());
  horizon_.ref.resize(refs.size());
  for (std::size_t k = 0; k < states.size(); ++k) {
    horizon_.p[k] = states[k].head<3>().cast<float>();
    horizon_.ref[k] = F(refs[k]);
  }
  recorder_.RecordHorizon(horizon_);
}

void StackReplay::SampleFrame() {
  const systems::estimators::LioFilter& f = stack_.lio->filter(*lio_);
  const std::int64_t index = f.last_mapped_frame_index();
  if (index < 0 || index == last_frame_) return;
  last_frame_ = index;
  // The frame the LIO read: its input, while it still holds the frame just mapped.
  const auto& cloud = stack_.lio->get_point_cloud_input_port().Eval<systems::PointCloud>(*lio_);
  const systems::PointCloud& deskewed = f.last_deskewed();
  if (cloud.frame_index != index || cloud.points.size() != deskewed.points.size()) return;
  const Eigen::Isometry3f X_WL = f.last_X_WL().cast<float>();
  viewer::FrameStride(cloud.size(), recorder_.params().frame_points, &stride_);
  frame_.t = f.last_mapped_time_s();
  frame_.t_start = cloud.frame_start_time_s;
  frame_.frame_index = static_cast<std::uint32_t>(index);
  frame_.origin = X_WL.translation();
  frame_.raw.resize(stride_.size());
  frame_.deskewed.resize(stride_.size());
  frame_.point_t.resize(stride_.size());
  double t_first = frame_.t;
  for (std::size_t k = 0; k < stride_.size(); ++k) {
    const systems::LidarPoint& p = cloud.points[static_cast<std::size_t>(stride_[k])];
    const systems::LidarPoint& d = deskewed.points[static_cast<std::size_t>(stride_[k])];
    frame_.raw[k] = X_WL * Eigen::Vector3f(p.x, p.y, p.z);
    frame_.deskewed[k] = X_WL * Eigen::Vector3f(d.x, d.y, d.z);
    frame_.point_t[k] = cloud.frame_start_time_s + p.time_offset_s;
    t_first = std::min(t_first, frame_.point_t[k]);
  }
  frame_.t_start = std::min(frame_.t_start, t_first);
  recorder_.RecordFrame(frame_);
}

void StackReplay::SampleLioMap(double t) {
  if (!recorder_.Due(viewer::Layer::kLioMap, t)) return;
  const systems::estimators::LioFilter& f = stack_.lio->filter(*lio_);
  const double leaf = f.map().params().leaf_size_m;
  f.map().CopyPoints(&map_points_);
  map_record_.t = t;
  map_record_.added.clear();
  for (const Eigen::Vector3f& p : map_points_) {
    const std::uint64_t key = PackKey(static_cast<long long>(std::floor(p.x() / leaf)),
                                      static_cast<long long>(std::floor(p.y() / leaf)),
                                      static_cast<long long>(std::floor(p.z() / leaf)));
    if (map_leaves_.insert(key).second) map_record_.added.push_back(p);
  }
  map_record_.total = static_cast<std::uint32_t>(map_points_.size());
  if (!map_record_.added.empty()) {
    recorder_.RecordMap(map_record_);
  } else {
    recorder_.Pass(viewer::Layer::kLioMap, t);
  }
}

void StackReplay::SampleOccupancy(double t) {
  if (!recorder_.Due(viewer::Layer::kOccupancy, t)) return;
  const systems::mapping::OccupancyMap& map = stack_.onboard_map->map(*map_);
  const std::vector<systems::mapping::VoxelKey> now = map.OccupiedVoxels();
  occupancy_record_.t = t;
  occupancy_record_.voxel_m = static_cast<float>(map.params().resolution_m);
  occupancy_record_.added.clear();
  occupancy_record_.removed.clear();
  std::unordered_set<std::uint64_t> current;
  current.reserve(now.size());
  for (const systems::mapping::VoxelKey& k : now) {
    const std::uint64_t key = PackKey(k.x, k.y, k.z);
    current.insert(key);
    if (occupied_.count(key) == 0) occupancy_record_.added.push_back(F(map.CenterOf(k)));
  }
  const double res = map.params().resolution_m;
  for (const std::uint64_t key : occupied_) {
    if (current.count(key) != 0) continue;
    const auto axis = [key](int i) { return static_cast<long long>((key >> (21 * i)) & ((1ULL << 21) - 1)) - (1LL << 20); };
    occupancy_record_.removed.push_back(
        Eigen::Vector3f(static_cast<float>((axis(0) + 0.5) * res), static_cast<float>((axis(1) + 0.5) * res),
                        static_cast<float>((axis(2) + 0.5) * res)));
  }
  occupied_ = std::move(current);
  if (!occupancy_record_.added.empty() || !occupancy_record_.removed.empty()) {
    recorder_.RecordOccupancy(occupancy_record_);
  } else {
    recorder_.Pass(viewer::Layer::kOccupancy, t);
  }
}

void StackReplay::SamplePlan(double t) {
  const auto& handle = stack_.planner->get_trajectory_output_port().Eval<systems::planning::TrajectoryHandle>(*planner_);
  const systems::planning::Trajectory* trajectory = handle.trajectory.get();
  if (trajectory == nullptr || trajectory == last_plan_) return;
  last_plan_ = trajectory;
  double t_begin = trajectory->start_time();
  if (const auto* spliced = dynamic_cast<const systems::planning::SplicedTrajectory*>(trajectory)) {
    const double splice = spliced->segment_start(spliced->num_segments() - 1);
    if (std::isfinite(splice)) t_begin = splice;
  }
  if (!std::isfinite(t_begin)) return;
  // A trajectory without an end (a hover) is drawn as its start.
  const double t_end = std::isfinite(trajectory->end_time()) ? std::max(trajectory->end_time(), t_begin) : t_begin;
  const int n = recorder_.params().plan_samples;
  plan_record_.t = t;
  plan_record_.t_begin = t_begin;
  plan_record_.t_end = t_end;
  plan_record_.p.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const double tk = t_begin + (t_end - t_begin) * k / (n - 1);
    plan_record_.p[static_cast<std::size_t>(k)] = F(trajectory->Eval(tk).position);
  }
  recorder_.RecordPlan(plan_record_);
}

}  // namespace spinner::examples
