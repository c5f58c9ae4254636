#include "spinner/systems/planning/local_planner.h"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include "spinner/systems/planning/minco_trajectory.h"
#include "spinner/systems/planning/spliced_trajectory.h"

namespace spinner::systems::planning {

using mapping::OccupancyMap;
using mapping::OccupancyMapHandle;

namespace {

[[noreturn]] void Bad(const std::string& field, const std::string& rule, double value) {
  std::ostringstream os;
  os << "LocalPlannerParams: " << field << " must be " << rule << ", got " << value;
  throw std::invalid_argument(os.str());
}

// What changes between updates, besides the counters.
struct PlannerState {
  TrajectoryHandle committed;
  Eigen::Vector3d goal = Eigen::Vector3d::Constant(NAN);
  std::uint64_t checked_map_version = 0;
  double last_plan_t = -1e300;
};

// The head of a trajectory at t: p, v, a (, j) as columns.
Eigen::Matrix3Xd HeadAt(const Trajectory& trajectory, double t, int order) {
  const FlatOutput f = trajectory.Eval(t);
  Eigen::Matrix3Xd head(3, order);
  head.col(0) = f.position;
  head.col(1) = f.velocity;
  head.col(2) = f.acceleration;
  if (order == 4) head.col(3) = f.jerk;
  return head;
}

}  // namespace

void LocalPlannerParams::Validate() const {
  if (!(update_rate_hz > 0) || !std::isfinite(update_rate_hz)) Bad("update_rate_hz", "> 0", update_rate_hz);
  if (!(update_offset_s >= 0) || !std::isfinite(update_offset_s)) Bad("update_offset_s", ">= 0", update_offset_s);
  if (!(replan_period_s > 0) || !std::isfinite(replan_period_s)) Bad("replan_period_s", "> 0", replan_period_s);
  if (!(latency_s >= 0) || !std::isfinite(latency_s)) Bad("latency_s", ">= 0", latency_s);
  if (!(horizon_m > 0) || !(horizon_m <= search.max_range_m)) {
    Bad("horizon_m", "> 0 and <= search.max_range_m (" + std::to_string(search.max_range_m) + ")", horizon_m);
  }
  if (!(min_progress_m >= 0) || !std::isfinite(min_progress_m)) Bad("min_progress_m", ">= 0", min_progress_m);
  if (!(brake_deceleration_m_s2 > 0) || !std::isfinite(brake_deceleration_m_s2)) {
    Bad("brake_deceleration_m_s2", "> 0", brake_deceleration_m_s2);
  }
  search.Validate();
  trajectory.Validate();
}

struct LocalPlanner::Workspace {
  explicit Workspace(const LocalPlannerParams& p) : search(p.search), optimizer(p.trajectory) {}
  PathSearch search;
  LocalTrajectoryOptimizer optimizer;
  std::vector<double> plan_ms;
};

LocalPlanner::LocalPlanner(std::shared_ptr<const Trajectory> initial, const LocalPlannerParams& params)
    : initial_(std::move(initial)), params_(params) {
  if (initial_ == nullptr) throw std::invalid_argument("LocalPlanner: the initial trajectory must not be null");
  params_.Validate();
  DeclareAbstractInputPort("map", Value<OccupancyMapHandle>(OccupancyMapHandle()));
  DeclareVectorInputPort("goal", 4);
  DeclareAbstractOutputPort("trajectory", &LocalPlanner::CalcTrajectory, TrajectoryHandle(),
                            OutputDependence::kStateOnly);
  DeclareVectorOutputPort("status", kPlannerStatusSize, &LocalPlanner::CalcStatus, OutputDependence::kStateOnly);
  PlannerState s0;
  s0.committed.trajectory = std::make_shared<SplicedTrajectory>(initial_);
  DeclareAbstractState(Value<PlannerState>(s0));
  Eigen::VectorXd x0 = Eigen::VectorXd::Zero(kPlannerStatusSize);
  x0[kPlannerLastSplice] = -1.0;
  DeclareDiscreteState(x0);
  workspace_ = DeclareScratch(Workspace(params_));
  DeclarePeriodicUnrestrictedUpdateEvent(1.0 / params_.update_rate_hz, params_.update_offset_s, &LocalPlanner::Update);
}

const std::vector<double>& LocalPlanner::plan_ms(const Context& context) const {
  return context.get_mutable_scratch<Workspace>(workspace_).plan_ms;
}

namespace {

// Whether `trajectory` from t to its end crosses inflated occupancy (outside the escape
// radius around its position at t).
bool Collides(const OccupancyMap& map, const Trajectory& trajectory, double t, const LocalTrajectoryParams& p) {
  const Eigen::Vector3d here = trajectory.Eval(t).position;
  const double escape2 = p.start_escape_radius_m * p.start_escape_radius_m;
  const double dt = p.check_step_m / p.max_velocity_m_s;
  const double end = trajectory.end_time();
  for (double s = t; s <= end + dt; s += dt) {
    const Eigen::Vector3d x = trajectory.Eval(std::min(s, end)).position;
    if ((x - here).squaredNorm() > escape2 && map.IsOccupiedInflated(x)) return true;
  }
  return false;
}

}  // namespace

LocalPlanResult PlanTowards(const OccupancyMap& map, const Eigen::Ref<const Eigen::Matrix3Xd>& head,
                            const Eigen::Vector3d& goal, const LocalPlannerParams& params, PathSearch* search,
                            LocalTrajectoryOptimizer* optimizer) {
  LocalPlanResult out;
  const Eigen::Vector3d start = head.col(0);
  // 1. The local goal.
  const double res = map.params().resolution_m;
  Eigen::Vector3d local = goal;
  const double dist = (goal - start).norm();
  if (dist > params.horizon_m) local = start + (goal - start) * (params.horizon_m / dist);
  const Eigen::Vector3d back = (start - local).normalized() * res;
  const int max_back = static_cast<int>(std::ceil((local - start).norm() / res));
  for (int i = 0; i < max_back; ++i) {
    const mapping::VoxelKey k = mapping::KeyOf(local, res);
    if (map.InWindow(k) && !map.IsOccupiedInflated(k)) break;
    local += back;
  }
  out.local_goal = local;
  // 2. Front end.
  const PathSearch::Result found = search->Search(map, start, local);
  out.search = found.status;
  out.expansions = found.expansions;
  out.partial = (found.status == PathSearch::Status::kNoPath || found.status == PathSearch::Status::kBudget) &&
                found.path.size() >= 2 && (found.path.back() - start).norm() >= params.min_progress_m;
  if (!((found.status == PathSearch::Status::kFound && found.path.size() >= 2) || out.partial)) return out;
  std::vector<int> kept;
  search->ShortcutPath(map, found.path, &kept);
  // 3. Back end.
  const LocalTrajectoryOptimizer::Result r = optimizer->Optimize(map, head, found.path, kept);
  out.trajectory = r.status;
  out.ok = r.status == LocalTrajectoryOptimizer::Status::kOk;
  return out;
}

void LocalPlanner::Update(const Context& context, State* state) const {
  const OccupancyMapHandle& handle = get_input_port(0).Eval<OccupancyMapHandle>(context);
  const Eigen::VectorXd& goal_in = get_input_port(1).Eval(context);
  if (handle.map == nullptr || !goal_in.allFinite()) return;
  const OccupancyMap& map = *handle.map;
  const double t = context.get_time();
  PlannerState& ps = state->get_mutable_abstract_state<PlannerState>(0);
  Eigen::VectorXd& status = state->get_mutable_discrete_state(0);
  const Trajectory& committed = *ps.committed.trajectory;
  const Eigen::Vector3d goal = goal_in.head<3>();

  bool collision = false, checked = false;
  if (handle.version != ps.checked_map_version) {
    ps.checked_map_version = handle.version;
    collision = Collides(map, committed, t, params_.trajectory);
    checked = true;
  }
  const bool goal_changed = !(goal == ps.goal);
  const bool ends_at_goal = (committed.Eval(committed.end_time()).position - goal).norm() < 1e-6;
  const bool due = t - ps.last_plan_t >= params_.replan_period_s - 1e-9 && !ends_at_goal;
  if (!collision && !goal_changed && !due) return;

  Workspace& ws = context.get_mutable_scratch<Workspace>(workspace_);
  const auto wall0 = std::chrono::steady_clock::now();
  ps.goal = goal;
  ps.last_plan_t = t;
  status[kPlannerAttempts] += 1;
  if (collision) status[kPlannerCollisionTriggers] += 1;
  const double ts = t + params_.latency_s;
  const int order = params_.trajectory.order;
  const Eigen::Matrix3Xd head = HeadAt(committed, ts, order);

  const LocalPlanResult plan = PlanTowards(map, head, goal, params_, &ws.search, &ws.optimizer);
  status[kPlannerLastExpansions] = plan.expansions;
  const bool ok = plan.ok;
  std::shared_ptr<const Trajectory> next;
  if (ok) next = std::make_shared<MincoTrajectory>(ws.optimizer.minco(), ts);
  if (ok) {
    status[kPlannerPlans] += 1;
  } else {
    status[kPlannerFailures] += 1;
    if (checked ? collision : Collides(map, committed, t, params_.trajectory)) {  // this map, checked once
      next = std::make_shared<MincoTrajectory>(MakeBrakingTrajectory(head, params_.brake_deceleration_m_s2), ts);
      status[kPlannerBrakes] += 1;
    }
  }
  if (next != nullptr) {
    ps.committed.trajectory = SplicedTrajectory::Splice(ps.committed.trajectory, std::move(next), ts, t);
    ps.committed.version += 1;
    status[kPlannerLastSplice] = ts;
  }
  const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - wall0).count();
  status[kPlannerLastMs] = ms;
  ws.plan_ms.push_back(ms);
}

void LocalPlanner::CalcTrajectory(const Context& context, TrajectoryHandle* handle) const {
  *handle = context.get_abstract_state<PlannerState>(0).committed;
}

void LocalPlanner::CalcStatus(const Context& context, Eigen::VectorXd* y) const { *y = context.get_discrete_state(0); }

}  // namespace spinner::systems::planning
