#include "spinner/systems/controllers/nmpc.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>


#include "spinner/optimization/least_squares_shooting.h"
#include "spinner/systems/controllers/nmpc_latency.h"
#include "spinner/systems/framework/state.h"
#include "spinner/systems/planning/reference.h"
#include "spinner/vehicle/body_state.h"

namespace spinner::systems {

using vehicle::BodyState;

using optimization::LeastSquaresShootingOcp;
using Ocp = LeastSquaresShootingOcp<NmpcModel>;

namespace {

[[noreturn]] void Bad(const std::string& type, const std::string& field, const std::string& why,
                      double value) {
  std::ostringstream os;
  os << type << ": " << field << " " << why << ", got " << value;
  throw std::invalid_argument(os.str());
}

// The plan kept in the Context: the NLP's last accepted (or shifted) solution.
struct NmpcPlan {
  optimization::NlpResult solution;
  bool valid = false;
  // The time of the update that last solved or shifted it (NaN before the first): the next
  // warm start shifts it by the time since, which is more than one period when an update is
  // skipped (an asynchronous NMPC whose previous solve is still running).
  double time_s = std::numeric_limits<double>::quiet_NaN();
  // With latency compensation: the thrusts output by the last updates, oldest first (before
  // the first update: the initial output), enough to cover [t - L - T, t].
  std::vector<Eigen::Vector3d> commands;
  // The reference positions of the last update's nodes (k = 0..N; NaN before the first):
  // what GetReferencePositions reports beside the plan. Sized at construction.
  std::vector<Eigen::Vector3d> reference_positions;
};

}  // namespace

double CalcYawDampingForSpinRate(const vehicle::VehicleModel& model, double spin_rate_rad_s) {
  if (!(spin_rate_rad_s > 0.0) || !std::isfinite(spin_rate_rad_s))
    Bad("CalcYawDampingForSpinRate", "spin rate", "must be finite and > 0", spin_rate_rad_s);
  const Eigen::Vector3d u = model.CalcHoverThrusts();
  const Eigen::Matrix<double, 4, 3> m_t = model.CalcFullAllocationMatrix();
  double tau_z = 0.0;
  for (int i = 0; i < 3; ++i) tau_z += m_t(3, i) * u[i];
  return std::abs(tau_z) / spin_rate_rad_s;
}

void ValidateNmpcParams(const NmpcParams& p) {
  const char* t = "NmpcParams";
  auto positive = [&](const char* field, double v) {
    if (!(v > 0.0) || !std::isfinite(v)) Bad(t, field, "must be finite and > 0", v);
  };
  positive("rate_hz", p.rate_hz);
  if (!(p.start_offset_s >= 0.0) || !std::isfinite(p.start_offset_s))
    Bad(t, "start_offset_s", "must be finite and >= 0", p.start_offset_s);
  if (p.horizon_stages < 1) Bad(t, "horizon_stages", "must be >= 1", p.horizon_stages);
  positive("stage_dt_s", p.stage_dt_s);
  if (p.rk4_substeps < 1) Bad(t, "rk4_substeps", "must be >= 1", p.rk4_substeps);
  if (1.0 / p.rate_hz > p.stage_dt_s * p.horizon_stages)
    Bad(t, "rate_hz", "must give a period shorter than the horizon", p.rate_hz);
  auto weights = [&](const char* field, const auto& w) {
    for (int i = 0; i < w.size(); ++i)
      if (!(w[i] >= 0.0) || !std::isfinite(w[i])) Bad(t, field, "must be finite and >= 0", w[i]);
  };
  weights("q_position", p.q_position);
  weights("q_tilt", p.q_tilt);
  weights("q_velocity", p.q_velocity);
  weights("q_tilt_rate", p.q_tilt_rate);
  weights("q_thrust", p.q_thrust);
  if (!(p.terminal_weight_scale >= 0.0) || !std::isfinite(p.terminal_weight_scale))
    Bad(t, "terminal_weight_scale", "must be finite and >= 0", p.terminal_weight_scale);
  if (!(p.yaw_damping_n_m_s >= 0.0) || !std::isfinite(p.yaw_damping_n_m_s))
    Bad(t, "yaw_damping_n_m_s", "must be finite and >= 0", p.yaw_damping_n_m_s);
  if (!(p.max_solve_time_s >= 0.0) || !std::isfinite(p.max_solve_time_s))
    Bad(t, "max_solve_time_s", "must be finite and >= 0 (0: one period)", p.max_solve_time_s);
  if (p.max_iterations < 1) Bad(t, "max_iterations", "must be >= 1", p.max_iterations);
  positive("tolerance", p.tolerance);
  if (!(p.latency_compensation_s >= 0.0) || !std::isfinite(p.latency_compensation_s) ||
      !(p.latency_compensation_s < p.horizon_stages * p.stage_dt_s))
    Bad(t, "latency_compensation_s", "must be finite, >= 0 and shorter than the horizon",
        p.latency_compensation_s);
}

// A per-Context solver: copying makes a fresh one for the same controller (the solver's
// internals are a cache, not state).
struct Nmpc::Workspace {
  explicit Workspace(const Nmpc* owner_in) : owner(owner_in), ocp(MakeOcp(*owner_in)) {}
  Workspace(const Workspace& other) : Workspace(other.owner) {}
  Workspace& operator=(const Workspace&) { return *this; }

  static std::unique_ptr<Ocp> MakeOcp(const Nmpc& nmpc) {
    const NmpcParams& p = nmpc.params_;
    optimization::MultipleShootingOptions o;
    o.num_stages = p.horizon_stages;
    o.dt = p.stage_dt_s;
    o.substeps = p.rk4_substeps;
    o.hessian = p.exact_hessian ? optimization::HessianApproximation::kExact
                                : optimization::HessianApproximation::kGaussNewton;
    o.solver.tolerance = p.tolerance;
    o.solver.max_iterations = p.max_iterations;
    o.solver.max_time_s = p.max_solve_time_s > 0.0 ? p.max_solve_time_s : 1.0 / p.rate_hz;
    o.solver.numeric_options["acceptable_tol"] = 100.0 * p.tolerance;
    o.solver.integer_options["acceptable_iter"] = 2;
    o.solver.integer_options["mumps_mem_percent"] = 5;
    // Measured on the closed-loop lemniscate (bench_nmpc): MUMPS's scaling and permutation
    // cost ~12 % of a warm solve and change nothing here; the start-point check ~4 %.
    // (Ipopt's gradient-based NLP scaling stays: without it a far reference, whose cost
    // gradient is ~1e5, no longer converges within the iteration limit.)
    o.solver.integer_options["mumps_permuting_scaling"] = 0;
    o.solver.integer_options["mumps_scaling"] = 0;
    o.solver.check_start_point = false;
    // Iterative refinement only when Ipopt's residual test asks for it (residual_ratio_max),
    // not one forced step per solve: one MUMPS back-solve fewer per iteration, ~8 % of a
    // warm solve (callgrind, bench_nmpc). The steps change at the linear solve's round-off;
    // the forest navigate mission's tracking figures are unchanged to 1e-5 m.
    o.solver.integer_options["min_refinement_steps"] = 0;
    auto ocp = std::make_unique<Ocp>(nmpc.model_, o);
    Eigen::Matrix<double, NmpcModel::NY, 1> w;
    w << p.q_position, p.q_tilt, p.q_velocity, p.q_tilt_rate, p.q_thrust;
    const Eigen::Matrix<double, NmpcModel::NYN, 1> w_n =
        p.terminal_weight_scale * w.head<NmpcModel::NYN>();
    ocp->SetWeights(w, w_n);
    ocp->SetInputBounds(Eigen::Vector3d::Constant(nmpc.u_min_), Eigen::Vector3d::Constant(nmpc.u_max_));
    return ocp;
  }

  const Nmpc* owner;
  std::unique_ptr<Ocp> ocp;
  // Latency compensation's shifted reference (reused, so that an update allocates nothing).
  planning::ReferenceHorizon shifted_reference;
};

Nmpc::Nmpc(const vehicle::VehicleModel& model, const NmpcParams& params)
    : params_((vehicle::ValidateVehicleModel(model), ValidateNmpcParams(params), params)),
      model_(model, params.yaw_damping_n_m_s) {
  time_limit_s_ = params_.max_solve_time_s > 0.0 ? params_.max_solve_time_s : period_s();
  split_ = model.CalcCollectiveSplit();
  hover_thrusts_ = model.CalcHoverThrusts();
  u_min_ = model.min_rotor_thrust_n();
  u_max_ = model.max_rotor_thrust_n();
  DeclareVectorInputPort("state", NmpcModel::NX);
  DeclareAbstractInputPort<planning::ReferenceHorizon>("reference");
  DeclareVectorInputPort("disturbance", 3);
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(6 + NmpcStats::kSize);
  initial.head<3>() = hover_thrusts_.cwiseMax(u_min_).cwiseMin(u_max_);
  outputs_ = DeclareDiscreteState(initial);
  NmpcPlan no_plan;
  no_plan.reference_positions.assign(static_cast<std::size_t>(params_.horizon_stages) + 1,
                                     Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN()));
  if (params_.latency_compensation_s > 0.0) {
    const int m = static_cast<int>(std::ceil(params_.latency_compensation_s / period_s() - 1e-9)) + 1;
    no_plan.commands.assign(static_cast<size_t>(m), initial.head<3>());
  }
  plan_ = DeclareAbstractState(no_plan);
  workspace_ = DeclareScratch(Workspace(this));
  DeclareVectorOutputPort("thrusts", 3, &Nmpc::CalcThrusts, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("wdot_ref", 3, &Nmpc::CalcWdot, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("stats", NmpcStats::kSize, &Nmpc::CalcStats,
                          OutputDependence::kStateOnly);
  DeclarePeriodicUnrestrictedUpdateEvent(period_s(), params_.start_offset_s, &Nmpc::Update);
}

Nmpc::~Nmpc() = default;

void Nmpc::CalcThrusts(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(outputs_).head<3>();
}
void Nmpc::CalcWdot(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(outputs_).segment<3>(3);
}
void Nmpc::CalcStats(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(outputs_).tail<NmpcStats::kSize>();
}

std::vector<BodyState::Vector<double>> Nmpc::GetPlannedStates(const Context& context) const {
  const NmpcPlan& plan = context.get_abstract_state<NmpcPlan>(plan_);
  std::vector<BodyState::Vector<double>> out;
  if (!plan.valid) return out;
  constexpr int nz = NmpcModel::NX + NmpcModel::NU;
  for (int k = 0; k <= params_.horizon_stages; ++k)
    out.push_back(plan.solution.x.segment<NmpcModel::NX>(k * nz));
  return out;
}

std::vector<Eigen::Vector3d> Nmpc::GetReferencePositions(const Context& context) const {
  const NmpcPlan& plan = context.get_abstract_state<NmpcPlan>(plan_);
  if (!std::isfinite(plan.time_s)) return {};
  return plan.reference_positions;
}

double Nmpc::GetPlanTime(const Context& context) const {
  return context.get_abstract_state<NmpcPlan>(plan_).time_s;
}

std::vector<Eigen::Vector3d> Nmpc::GetPlannedInputs(const Context& context) const {
  const NmpcPlan& plan = context.get_abstract_state<NmpcPlan>(plan_);
  std::vector<Eigen::Vector3d> out;
  if (!plan.valid) return out;
  constexpr int nz = NmpcModel::NX + NmpcModel::NU;
  for (int k = 0; k < params_.horizon_stages; ++k)
    out.push_back(plan.solution.x.segment<NmpcModel::NU>(k * nz + NmpcModel::NX));
  return out;
}

void Nmpc::Update(const Context& context, State* state) const {
  constexpr int NX = NmpcModel::NX;
  Eigen::VectorXd& out = state->get_mutable_discrete_state(outputs_);
  NmpcPlan& plan = state->get_mutable_abstract_state<NmpcPlan>(plan_);
  Ocp& ocp = *context.get_mutable_scratch<Workspace>(workspace_).ocp;
  const int n = params_.horizon_stages;
  const double t_now = context.get_time();
  double elapsed = period_s();
  if (std::isfinite(plan.time_s) && std::abs(t_now - plan.time_s - period_s()) > 1e-9) elapsed = t_now - plan.time_s;
  const double shift_stages = std::max(0.0, elapsed) / params_.stage_dt_s;
  plan.time_s = t_now;
  out[6 + NmpcStats::kSolves] += 1.0;

  const auto& reference = get_reference_input_port().Eval<planning::ReferenceHorizon>(context);
  if (static_cast<int>(reference.points.size()) != n + 1 ||
      std::abs(reference.dt_s - params_.stage_dt_s) > 1e-12) {
    std::ostringstream os;
    os << "Nmpc '" << get_name() << "': the reference horizon has " << reference.points.size()
       << " points at dt " << reference.dt_s << " s, but the controller needs " << n + 1
       << " points at dt " << params_.stage_dt_s << " s (N = " << n << ")";
    throw std::runtime_error(os.str());
  }

  // Fallback: the previous plan moved forward in time (or hover), counted as a failure.
  auto fall_back = [&](int status) {
    out[6 + NmpcStats::kFailures] += 1.0;
    out[6 + NmpcStats::kStatus] = status;
    out[6 + NmpcStats::kIterations] = 0.0;
    Eigen::Vector3d u = hover_thrusts_;
    if (plan.valid) {
      ocp.Shift(&plan.solution, shift_stages);
      u = plan.solution.x.segment<3>(NX);
    }
    return u;
  };

  Eigen::Matrix<double, NX, 1> x = get_state_input_port().Eval(context);
  Eigen::Vector3d u0;
  if (!x.allFinite() || BodyState::QuaternionCoeffs(x).norm() < 0.5) {
    u0 = fall_back(-1);
  } else {
    Eigen::Vector4d q = BodyState::QuaternionCoeffs(x).normalized();
    if (plan.valid && q.dot(BodyState::QuaternionCoeffs(plan.solution.x.head<NX>())) < 0.0) q = -q;
    BodyState::QuaternionCoeffs(x) = q;
    Eigen::Vector3d d = get_disturbance_input_port().Eval(context);
    if (!d.allFinite()) d.setZero();
    const planning::ReferenceHorizon* ref = &reference;
    const double latency = params_.latency_compensation_s;
    if (latency > 0.0) {
      // The commands already on their way for [t, t + L]: the one output at t - i T acts
      // over [t - i T + L, t - (i - 1) T + L) (i = M..1, oldest first in the history), so
      // on the schedule's axis (entry j over [j T, (j + 1) T)) time t is at M T - L.
      ocp.mutable_model().set_disturbance(d);
      Workspace& ws = context.get_mutable_scratch<Workspace>(workspace_);
      const double history_offset = static_cast<double>(plan.commands.size()) * period_s() - latency;
      x = PredictNmpcState(ocp.model(), x, plan.commands, period_s(), history_offset, latency,
                           params_.stage_dt_s / params_.rk4_substeps);
      const double norm = BodyState::QuaternionCoeffs(x).norm();
      if (std::isfinite(norm) && norm > 0.0) BodyState::QuaternionCoeffs(x) /= norm;
      ShiftReferenceHorizon(reference, latency, &ws.shifted_reference);
      ref = &ws.shifted_reference;
    }
    for (int k = 0; k <= n; ++k) plan.reference_positions[static_cast<size_t>(k)] = ref->points[static_cast<size_t>(k)].position;
    bool reference_ok = x.allFinite();
    for (int k = 0; k <= n && reference_ok; ++k) {
      const planning::ReferencePoint& r = ref->points[static_cast<size_t>(k)];
      Eigen::Matrix<double, NmpcModel::NP, 1> p;
      p << r.position, r.attitude.w(), r.attitude.x(), r.attitude.y(), r.attitude.z(), r.velocity,
          r.thrust_axis_rate, r.collective_thrust_n * split_;
      if (!p.allFinite()) {
        reference_ok = false;
        break;
      }
      ocp.SetParameters(k, p);
    }
    if (!reference_ok) {
      u0 = fall_back(-1);
    } else {
      ocp.mutable_model().set_disturbance(d);
      ocp.SetInitialState(x);
      ocp.SetInputGuess(ref->points.front().collective_thrust_n * split_);
      if (plan.valid) ocp.Shift(&plan.solution, shift_stages);
      // A cold solve (the first, before take-off on a real vehicle) may take longer.
      ocp.set_max_time(plan.valid ? time_limit_s_ : kColdSolveTimeFactor * time_limit_s_);
      if (params_.accept_iteration_limit)  // the plan to iterate on must first converge
        ocp.set_max_iterations(plan.valid ? params_.max_iterations
                                          : std::max(params_.max_iterations,
                                                     kColdSolveMinIterations));
      const Ocp::Result result = ocp.Solve(plan.valid ? &plan.solution : nullptr);
      out[6 + NmpcStats::kSolveMs] = result.nlp.solve_time_ms;
      out[6 + NmpcStats::kSolveCpuMs] = result.nlp.cpu_time_ms;
      const bool accepted =
          result.nlp.success() ||
          (params_.accept_iteration_limit && plan.valid &&
           result.nlp.status == optimization::NlpStatus::kMaxIterations);
      if (accepted && result.nlp.x.size() == ocp.problem().num_variables &&
          result.nlp.x.allFinite()) {
        plan.solution = result.nlp;
        plan.valid = true;
        u0 = result.u.front();
        out[6 + NmpcStats::kStatus] = static_cast<double>(result.nlp.status);
        out[6 + NmpcStats::kIterations] = result.nlp.iterations;
        out[6 + NmpcStats::kCost] = result.nlp.objective;
      } else {
        // The plan was shifted already; fall_back must not shift it again.
        out[6 + NmpcStats::kFailures] += 1.0;
        out[6 + NmpcStats::kStatus] = static_cast<double>(result.nlp.status);
        out[6 + NmpcStats::kIterations] = result.nlp.iterations;
        u0 = plan.valid ? Eigen::Vector3d(plan.solution.x.segment<3>(NX))
                        : hover_thrusts_;
      }
    }
  }
  if (!u0.allFinite()) u0 = hover_thrusts_;
  u0 = u0.cwiseMax(u_min_).cwiseMin(u_max_);
  out.head<3>() = u0;
  if (!plan.commands.empty()) {  // latency compensation's history: drop the oldest
    std::rotate(plan.commands.begin(), plan.commands.begin() + 1, plan.commands.end());
    plan.commands.back() = u0;
  }
  Eigen::Vector3d w = BodyState::AngularVelocity(x);
  if (!w.allFinite()) w.setZero();
  Eigen::Vector3d wdot = model_.AngularAcceleration<double>(w, u0);
  if (!wdot.allFinite()) wdot.setZero();
  out.segment<3>(3) = wdot;
}

}  // namespace spinner::systems
