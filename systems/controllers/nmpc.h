#pragma once
/// @file
/// Nmpc: the paper's nonlinear model predictive controller (Section III-B, Eqs. 7-11,
/// Table III), solved by direct multiple shooting with Ipopt.
///
/// @code
///                                        +------+
///   state [13] p, q_WB, v_W, w_B  ------>|      |---> thrusts [3] N           u_0 of the plan
///   reference  ReferenceHorizon   ------>| Nmpc |---> wdot_ref [3] rad/s^2, B  model's dw_B/dt at (x, u_0)
///     (N + 1 points at t + k dt)         |      |---> stats [7]: status, iterations, solve_ms,
///   disturbance [3] m/s^2, W  ---------->|      |       solves, failures, cost, solve_cpu_ms
///     (DisturbanceObserver, or zero)     +------+
/// @endcode
/// The outputs hold the last update's values (discrete state only, no feedthrough). Before
/// the first update: hover thrusts, zero wdot_ref, zero stats.
///
/// Every period 1 / rate_hz (a periodic unrestricted update at t_k = start_offset_s + k / rate_hz):
/// @code
///   x = state; if not finite or |q| < 0.5: hold outputs, ++failures, status = -1; done.
///   q <- q / |q|, sign chosen to match the previous plan's x_0 (the cost is sign-free; the
///        warm start is not)
///   d = disturbance, if finite (else 0): the model's d over the whole horizon
///   if L = latency_compensation_s > 0 (nmpc_latency.h):
///     x <- the model's prediction at t + L from x under the thrusts already commanded for
///          [t, t + L]: the output of the update at t - i T (T = 1 / rate_hz) acts over
///          [t - i T + L, t - (i - 1) T + L), the initial output before the first update
///          (the last ceil(L / T) + 1 outputs are kept in the Context); q renormalized
///     reference <- the reference shifted by L (point k at t + L + k dt)
///   p_k = [p_ref; q_ref; v_ref; zdot_ref; u_ref = T_ref c] of reference point k, k = 0..N
///         (c = M^-1 (1, 0, 0): the thrust split of zero roll/pitch torque)
///   solve the OCP of nmpc_model.h: warm from the previous plan shifted by
///         (1 / rate_hz) / dt stages (primal and dual; least_squares_shooting.h), cold with
///         hover inputs on the very first update or when there is no plan to shift
///   success (Ipopt solved or acceptable; or, with accept_iteration_limit, a warm solve
///         stopped at max_iterations): u_0 of the new plan; it becomes the plan
///   otherwise (infeasible, iteration or time limit, evaluation error): ++failures; u_0 of
///         the shifted previous plan, which becomes the plan (or hover thrusts if none)
///   thrusts = clamp(u_0, u_min, u_max);  wdot_ref = dw_B/dt of the model at (x, thrusts)
///        (with L > 0: u_0 is the command for t + L, and x the predicted state)
/// @endcode
/// The time limit is max_solve_time_s of CPU time (default: one period), so that a real-time
/// backend never waits on the solver for longer than a period; a cold solve (the first one,
/// which on a vehicle happens on the ground before take-off) gets kColdSolveTimeFactor times
/// that. The outputs are always finite
/// and within [u_min, u_max] = k_t [min_rpm^2, max_rpm^2]. The prediction model's m, g, J, D,
/// allocation (Eq. 5), k_t and rpm limits are those of the vehicle::VehicleModel it is given.
///
/// State in the Context: the outputs and statistics (discrete), the current plan (abstract:
/// the NLP's primal and dual solution, so a copied Context continues identically). The Ipopt
/// application and the OCP's buffers are a per-Context workspace (scratch), created when
/// the Context is.
///
/// The reference is checked at each update: it must have N + 1 points and the NMPC's dt, or
/// the update throws std::runtime_error naming both (a wiring mistake, not a flight event).

#include <cstdint>
#include <memory>

#include <Eigen/Core>

#include "spinner/systems/controllers/nmpc_model.h"
#include "spinner/systems/framework/leaf_system.h"

namespace spinner::systems {

class State;

/// The settings and weights; the vehicle comes in as a vehicle::VehicleModel.
struct NmpcParams {
  double rate_hz = 100.0;       ///< solves per second
  /// The first solve's time (updates at start_offset_s + k / rate_hz): e.g. one sample after a
  /// state source that takes its first sample at t = 0, so that the NMPC never reads the
  /// source's empty output.
  double start_offset_s = 0.0;
  int horizon_stages = 20;      ///< N (paper)
  double stage_dt_s = 0.05;     ///< dt (paper)
  int rk4_substeps = 1;         ///< RK4 steps per stage
  bool exact_hessian = false;   ///< false: Gauss-Newton
  // Weights (Table III; see nmpc_model.h for the residuals they multiply).
  Eigen::Vector3d q_position{100.0, 100.0, 800.0};
  Eigen::Vector2d q_tilt{60.0, 60.0};
  Eigen::Vector3d q_velocity{1.0, 1.0, 1.0};
  Eigen::Vector3d q_tilt_rate{1.0, 1.0, 1.0};
  Eigen::Vector3d q_thrust{1.0, 1.0, 1.0};
  double terminal_weight_scale = 1.0;  ///< Q_N = scale Q (paper: 1)
  /// c_psi of nmpc_model.h, N m s: the plates' yaw damping the prediction assumes
  /// (CalcYawDampingForSpinRate).
  double yaw_damping_n_m_s = 0.0;
  // Solver.
  double max_solve_time_s = 0.0;  ///< CPU time limit per solve; 0: one period
  int max_iterations = 30;
  /// Opt-in real-time-iteration style: a warm solve that stops at max_iterations (Ipopt's
  /// Maximum_Iterations_Exceeded, finite point) is used as the plan instead of falling back
  /// to the shifted previous one (status kMaxIterations, not counted as a failure). With a
  /// small max_iterations (1-2) this bounds the work per update; the cold solve must still
  /// converge (with at least kColdSolveMinIterations). Default false: the paper's converged
  /// NMPC.
  bool accept_iteration_limit = false;
  double tolerance = 1e-4;         ///< Ipopt tol (acceptable at 100x)
  /// L, s: the time from an update to its command acting on the vehicle (actuation and
  /// estimation delay). 0: plan from the measured state (no compensation). L > 0: plan from
  /// the state the model predicts at t + L and against the reference shifted by L
  /// (nmpc_latency.h); in [0, horizon_stages stage_dt_s).
  double latency_compensation_s = 0.0;
};

/// Throws std::invalid_argument "NmpcParams: <field> ..." naming the first bad field.
void ValidateNmpcParams(const NmpcParams& params);

/// Indices of the stats output.
struct NmpcStats {
  static constexpr int kStatus = 0;      ///< NlpStatus as int (0 solved, 1 acceptable, ...); -1 invalid input
  static constexpr int kIterations = 1;
  static constexpr int kSolveMs = 2;     ///< wall clock of the solve
  static constexpr int kSolves = 3;      ///< updates so far
  static constexpr int kFailures = 4;    ///< updates that fell back
  static constexpr int kCost = 5;        ///< the plan's cost
  static constexpr int kSolveCpuMs = 6;  ///< CPU time of the solve (this thread's)
  static constexpr int kSize = 7;
};

class Nmpc final : public LeafSystem {
 public:
  static constexpr double kColdSolveTimeFactor = 20.0;
  /// With accept_iteration_limit, the cold solve's iteration limit is at least this.
  static constexpr int kColdSolveMinIterations = 30;

  /// @throws std::invalid_argument as ValidateVehicleModel and ValidateNmpcParams.
  Nmpc(const vehicle::VehicleModel& model, const NmpcParams& params);
  ~Nmpc() override;

  const NmpcParams& params() const { return params_; }
  /// The prediction model (its vehicle(): the VehicleModel given).
  const NmpcModel& model() const { return model_; }
  double period_s() const { return 1.0 / params_.rate_hz; }
  double min_thrust_n() const { return u_min_; }
  double max_thrust_n() const { return u_max_; }
  /// c = M^-1 (1, 0, 0) (vehicle::VehicleModel::CalcCollectiveSplit).
  const Eigen::Vector3d& collective_split() const { return split_; }
  /// The model's hover thrusts, the outputs before the first solve and the fallback without
  /// a plan (vehicle::VehicleModel::CalcHoverThrusts).
  const Eigen::Vector3d& hover_thrusts() const { return hover_thrusts_; }

  const InputPort& get_state_input_port() const { return get_input_port(0); }
  const InputPort& get_reference_input_port() const { return get_input_port(1); }
  const InputPort& get_disturbance_input_port() const { return get_input_port(2); }
  const OutputPort& get_thrusts_output_port() const { return get_output_port(0); }
  const OutputPort& get_wdot_ref_output_port() const { return get_output_port(1); }
  const OutputPort& get_stats_output_port() const { return get_output_port(2); }

  /// The current plan's predicted states x_0..x_N (empty before the first solve). x_0 is the
  /// state the plan started from: the measured one, or with latency compensation the
  /// predicted one.
  std::vector<vehicle::BodyState::Vector<double>> GetPlannedStates(const Context& context) const;
  /// The reference positions p_ref of the nodes k = 0..N that the last update planned against
  /// (with latency compensation, the shifted reference), W; empty before the first update. With
  /// GetPlannedStates, the predicted horizon a viewer draws; reading them changes nothing.
  std::vector<Eigen::Vector3d> GetReferencePositions(const Context& context) const;
  /// The time of the update that last solved or shifted the plan (NaN before the first).
  double GetPlanTime(const Context& context) const;
  /// The current plan's inputs u_0..u_{N-1}, N (empty before the first solve).
  std::vector<Eigen::Vector3d> GetPlannedInputs(const Context& context) const;

  struct Workspace;  // nmpc.cc

 private:
  void Update(const Context& context, State* state) const;
  void CalcThrusts(const Context& context, Eigen::VectorXd* y) const;
  void CalcWdot(const Context& context, Eigen::VectorXd* y) const;
  void CalcStats(const Context& context, Eigen::VectorXd* y) const;

  NmpcParams params_;
  NmpcModel model_;
  Eigen::Vector3d split_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d hover_thrusts_ = Eigen::Vector3d::Zero();
  double u_min_ = 0, u_max_ = 0, time_limit_s_ = 0;
  int outputs_ = -1, plan_ = -1, workspace_ = -1;
};

}  // namespace spinner::systems
