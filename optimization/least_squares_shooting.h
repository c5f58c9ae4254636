#pragma once
/// @file
/// A direct-multiple-shooting OCP with a nonlinear least-squares cost (the form of the
/// paper's NMPC, Eq. 8, and of ACADO's), on NlpSolver:
///
/// @verbatim
///   minimize   sum_{k<N} 1/2 |r(x_k, u_k; p_k)|_W^2 + 1/2 |r_N(x_N; p_N)|_{W_N}^2
///   subject to x_0 = x_init,  x_{k+1} - F(x_k, u_k) = 0,  u_lower <= u_k <= u_upper
/// @endverbatim
/// r and r_N are residual vectors (for a tracking cost, errors to a reference), p_k a
/// per-stage parameter vector (the reference), W and W_N diagonal weights >= 0. F is as in
/// multiple_shooting.h (`substeps` RK4 steps over dt). MultipleShootingOcp is the special
/// case r = [x - x_ref; u - u_ref].
///
/// The model, written once and templated on the scalar:
/// @code
///   struct Model {
///     static constexpr int NX, NU, NY, NYN, NP;
///     template <class T> Vector<T, NX> Dynamics(const Vector<T, NX>& x, const Vector<T, NU>& u) const;
///     template <class T> Vector<T, NY> StageResidual(const Vector<T, NX>& x,
///         const Vector<T, NU>& u, const Vector<double, NP>& p) const;
///     template <class T> Vector<T, NYN> TerminalResidual(const Vector<T, NX>& x,
///         const Vector<double, NP>& p) const;
///   };
/// @endcode
///
/// Derivatives, all by forward AutoDiff with fixed-size derivative vectors: the gradient
/// J_r^T W r, the dynamics Jacobian blocks, and the Hessian of the Lagrangian per stage as the
/// (NX+NU) lower triangle (and the terminal NX lower triangle) -- dense for kExact, its
/// structural nonzeros for kGaussNewton (BuildHessianPattern):
///  - kGaussNewton (default): J_r^T W J_r, the generalized Gauss-Newton matrix (positive
///    semidefinite; residual and constraint curvature dropped);
///  - kExact: plus sum_i (W r)_i d2 r_i (nested AutoDiff) and the dynamics curvature
///    -sum_i lambda_i d2 F_i;
///  - kQuasiNewton: Ipopt's limited-memory BFGS.
/// The NLP layout and sparsity are those of multiple_shooting.h.
///
/// Warm starts are explicit (the caller keeps the previous solution, e.g. in a Context):
/// Solve(&warm) starts from `warm` (x_0 replaced by x_init, inputs clamped to the bounds);
/// Shift() moves a solution forward in time by a (fractional) number of stages.

#include <algorithm>
#include <limits>
#include <random>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "spinner/optimization/multiple_shooting.h"
#include "spinner/optimization/nlp.h"
#include "spinner/optimization/shooting_discretization.h"

namespace spinner::optimization {

template <class Model>
class LeastSquaresShootingOcp {
 public:
  static constexpr int NX = Model::NX;
  static constexpr int NU = Model::NU;
  static constexpr int NZ = NX + NU;
  static constexpr int NY = Model::NY;
  static constexpr int NYN = Model::NYN;
  static constexpr int NP = Model::NP;
  using StateVector = Vector<double, NX>;
  using InputVector = Vector<double, NU>;
  using ParameterVector = Vector<double, NP>;
  using StageVector = Vector<double, NZ>;

  struct Result {
    NlpResult nlp;
    std::vector<StateVector> x;  ///< [N+1], empty if the solver returned no point
    std::vector<InputVector> u;  ///< [N]
  };

  explicit LeastSquaresShootingOcp(const Model& model = Model(),
                                   const MultipleShootingOptions& options = {})
      : options_((options.Validate(), options)),
        discretization_(model, options_.dt, options_.substeps),
        solver_(options.solver) {
    const int n_stages = options_.num_stages;
    x_init_.setZero();
    u_guess_.setZero();
    params_.assign(static_cast<size_t>(n_stages + 1), ParameterVector::Zero());
    w_.setOnes();
    w_n_.setOnes();
    u_lower_.setConstant(-std::numeric_limits<double>::infinity());
    u_upper_.setConstant(std::numeric_limits<double>::infinity());
    BuildProblem();
  }
  LeastSquaresShootingOcp(const LeastSquaresShootingOcp&) = delete;
  LeastSquaresShootingOcp& operator=(const LeastSquaresShootingOcp&) = delete;

  int num_stages() const { return options_.num_stages; }
  const MultipleShootingOptions& options() const { return options_; }
  const NlpProblem& problem() const { return problem_; }
  const Model& model() const { return discretization_.model(); }
  /// For model parameters that change between solves (e.g. a measured disturbance).
  Model& mutable_model() {
    ++generation_;
    return discretization_.mutable_model();
  }
  const ShootingDiscretization<Model>& discretization() const { return discretization_; }

  void SetInitialState(const StateVector& x_init) {
    if (!x_init.allFinite()) throw std::invalid_argument("SetInitialState: x_init is not finite");
    x_init_ = x_init;
  }
  /// The inputs of a cold start (clamped to the bounds).
  void SetInputGuess(const InputVector& u) { u_guess_ = u; }
  /// Stage k's parameters, k in [0, N] (N: the terminal residual's).
  void SetParameters(int k, const ParameterVector& p) {
    if (k < 0 || k > num_stages())
      throw std::out_of_range("SetParameters: stage " + std::to_string(k) + " not in [0, " +
                              std::to_string(num_stages()) + "]");
    if (!p.allFinite())
      throw std::invalid_argument("SetParameters: stage " + std::to_string(k) +
                                  " parameters are not finite");
    params_[static_cast<size_t>(k)] = p;
    ++generation_;
  }
  void SetWeights(const Vector<double, NY>& w, const Vector<double, NYN>& w_terminal) {
    if ((w.array() < 0).any() || (w_terminal.array() < 0).any() || !w.allFinite() ||
        !w_terminal.allFinite())
      throw std::invalid_argument("SetWeights: weights must be finite and >= 0");
    w_ = w;
    w_n_ = w_terminal;
    ++generation_;
  }
  void SetInputBounds(const InputVector& lower, const InputVector& upper) {
    if ((lower.array() > upper.array()).any() || lower.hasNaN() || upper.hasNaN())
      throw std::invalid_argument("SetInputBounds: lower > upper or NaN");
    u_lower_ = lower;
    u_upper_ = upper;
  }
  const InputVector& input_lower() const { return u_lower_; }
  const InputVector& input_upper() const { return u_upper_; }

  /// The wall-clock limit of later solves (see NlpSolver::set_max_time).
  void set_max_time(double seconds) { solver_.set_max_time(seconds); }
  /// The iteration limit of later solves (see NlpSolver::set_max_iterations).
  void set_max_iterations(int iterations) { solver_.set_max_iterations(iterations); }

  /// The cost at a point of the NLP layout (for tests and diagnostics).
  double Cost(const Eigen::VectorXd& z) const { return problem_.objective(z); }

  /// Solves from `warm_start` (a previous, shifted solution) or, if null, cold (every state
  /// x_init, every input the guess).
  Result Solve(const NlpResult* warm_start = nullptr) {
    ++generation_;  // e.g. a model changed through a reference kept from mutable_model()
    problem_.g_lower.template head<NX>() = x_init_;
    problem_.g_upper.template head<NX>() = x_init_;
    const InputVector u0 = u_guess_.cwiseMax(u_lower_).cwiseMin(u_upper_);
    for (int k = 0; k < num_stages(); ++k) {
      problem_.x_lower.template segment<NU>(k * NZ + NX) = u_lower_;
      problem_.x_upper.template segment<NU>(k * NZ + NX) = u_upper_;
      problem_.x_initial.template segment<NX>(k * NZ) = x_init_;
      problem_.x_initial.template segment<NU>(k * NZ + NX) = u0;
    }
    problem_.x_initial.template tail<NX>() = x_init_;
    Result out;
    if (warm_start != nullptr) {
      warm_ = *warm_start;
      if (warm_.x.size() == problem_.num_variables) {
        warm_.x.template head<NX>() = x_init_;
        for (int k = 0; k < num_stages(); ++k) {
          auto uk = warm_.x.template segment<NU>(k * NZ + NX);
          uk = uk.cwiseMax(u_lower_).cwiseMin(u_upper_);
        }
      }
      out.nlp = solver_.Solve(problem_, &warm_);
    } else {
      out.nlp = solver_.Solve(problem_);
    }
    if (out.nlp.x.size() == problem_.num_variables) {
      out.x.reserve(static_cast<size_t>(num_stages() + 1));
      out.u.reserve(static_cast<size_t>(num_stages()));
      for (int k = 0; k <= num_stages(); ++k)
        out.x.push_back(out.nlp.x.template segment<NX>(k * NZ));
      for (int k = 0; k < num_stages(); ++k)
        out.u.push_back(out.nlp.x.template segment<NU>(k * NZ + NX));
    }
    return out;
  }

  /// Moves `solution` forward by `stages` stages (see internal::ShiftShootingSolution).
  void Shift(NlpResult* solution, double stages = 1.0) const {
    internal::ShiftShootingSolution(NX, NU, num_stages(), solution, stages);
  }

 private:
  StateVector X(const ConstVectorRef& z, int k) const { return z.template segment<NX>(k * NZ); }
  InputVector U(const ConstVectorRef& z, int k) const {
    return z.template segment<NU>(k * NZ + NX);
  }
  const ParameterVector& P(int k) const { return params_[static_cast<size_t>(k)]; }

  auto StageFunction(int k) const {
    return [this, k](const auto& zk) {
      using T = typename std::decay_t<decltype(zk)>::Scalar;
      return model().template StageResidual<T>(Vector<T, NX>(zk.template head<NX>()),
                                               Vector<T, NU>(zk.template tail<NU>()), P(k));
    };
  }
  auto TerminalFunction() const {
    return [this](const auto& x) {
      using T = typename std::decay_t<decltype(x)>::Scalar;
      return model().template TerminalResidual<T>(x, P(num_stages()));
    };
  }
  StageVector Z(const ConstVectorRef& z, int k) const { return z.template segment<NZ>(k * NZ); }

  // The entries (row, col), row >= col, of the stage and terminal Hessian blocks: all of the
  // lower triangle for the exact Hessian; for Gauss-Newton the structural nonzeros of
  // J_r^T J_r, found from |J_r|^T |J_r| at three pseudo-random points (z and p uniform in
  // [-1, 1], quaternion-like blocks included: a coincidental zero at all three is
  // measure-zero), plus the diagonal.
  void BuildHessianPattern(bool exact) {
    Eigen::Matrix<bool, NZ, NZ> stage = Eigen::Matrix<bool, NZ, NZ>::Constant(exact);
    Eigen::Matrix<bool, NX, NX> terminal = Eigen::Matrix<bool, NX, NX>::Constant(exact);
    if (!exact) {
      std::mt19937_64 rng(0x5eed);
      std::uniform_real_distribution<double> uniform(-1.0, 1.0);
      for (int trial = 0; trial < 3; ++trial) {
        StageVector z;
        ParameterVector p;
        for (int i = 0; i < NZ; ++i) z[i] = uniform(rng);
        for (int i = 0; i < NP; ++i) p[i] = uniform(rng);
        auto stage_fn = [this, &p](const auto& zk) {
          using T = typename std::decay_t<decltype(zk)>::Scalar;
          return model().template StageResidual<T>(Vector<T, NX>(zk.template head<NX>()),
                                                   Vector<T, NU>(zk.template tail<NU>()), p);
        };
        auto terminal_fn = [this, &p](const auto& x) {
          using T = typename std::decay_t<decltype(x)>::Scalar;
          return model().template TerminalResidual<T>(x, p);
        };
        Eigen::Matrix<double, NY, NZ> j;
        EvalWithJacobian<NZ, NY>(stage_fn, z, &j);
        const Eigen::Matrix<double, NZ, NZ> js = j.cwiseAbs().transpose() * j.cwiseAbs();
        Eigen::Matrix<double, NYN, NX> jn;
        EvalWithJacobian<NX, NYN>(terminal_fn, StateVector(z.template head<NX>()), &jn);
        const Eigen::Matrix<double, NX, NX> jns = jn.cwiseAbs().transpose() * jn.cwiseAbs();
        stage = stage.array() || (js.array() > 0.0);
        terminal = terminal.array() || (jns.array() > 0.0);
      }
    }
    stage_pattern_.clear();
    terminal_pattern_.clear();
    for (int a = 0; a < NZ; ++a)
      for (int b = 0; b <= a; ++b)
        if (a == b || stage(a, b)) stage_pattern_.emplace_back(a, b);
    for (int a = 0; a < NX; ++a)
      for (int b = 0; b <= a; ++b)
        if (a == b || terminal(a, b)) terminal_pattern_.emplace_back(a, b);
    problem_.hessian_rows.clear();
    problem_.hessian_cols.clear();
    for (int k = 0; k < num_stages(); ++k)
      for (const auto& [a, b] : stage_pattern_) {
        problem_.hessian_rows.push_back(k * NZ + a);
        problem_.hessian_cols.push_back(k * NZ + b);
      }
    for (const auto& [a, b] : terminal_pattern_) {
      problem_.hessian_rows.push_back(num_stages() * NZ + a);
      problem_.hessian_cols.push_back(num_stages() * NZ + b);
    }
  }

  void BuildProblem() {
    const bool dense = options_.hessian != HessianApproximation::kQuasiNewton;
    internal::BuildShootingStructure(NX, NU, num_stages(), dense, &problem_,
                                     /*dense_terminal=*/true);
    if (dense) BuildHessianPattern(options_.hessian == HessianApproximation::kExact);
    const int n_stages = num_stages();
    problem_.objective = [this, n_stages](const ConstVectorRef& z) {
      double f = 0.0;
      for (int k = 0; k < n_stages; ++k) {
        const Vector<double, NY> r = model().template StageResidual<double>(X(z, k), U(z, k), P(k));
        f += 0.5 * r.cwiseProduct(w_).dot(r);
      }
      const Vector<double, NYN> r =
          model().template TerminalResidual<double>(X(z, n_stages), P(n_stages));
      return f + 0.5 * r.cwiseProduct(w_n_).dot(r);
    };
    problem_.gradient = [this, n_stages](const ConstVectorRef& z, VectorRef g) {
      const ResidualJacobians& rj = EvalResidualJacobians(z);
      for (int k = 0; k < n_stages; ++k) {
        const auto& jac = rj.stage_jac[static_cast<size_t>(k)];
        g.template segment<NZ>(k * NZ) =
            jac.transpose() * rj.stage_r[static_cast<size_t>(k)].cwiseProduct(w_);
      }
      g.template segment<NX>(n_stages * NZ) =
          rj.terminal_jac.transpose() * rj.terminal_r.cwiseProduct(w_n_);
    };
    problem_.constraints = [this, n_stages](const ConstVectorRef& z, VectorRef g) {
      g.template head<NX>() = X(z, 0);
      for (int k = 0; k < n_stages; ++k)
        g.template segment<NX>((k + 1) * NX) =
            X(z, k + 1) - discretization_.template Discretize<double>(X(z, k), U(z, k));
    };
    problem_.jacobian = [this, n_stages](const ConstVectorRef& z, VectorRef v) {
      int e = 0;
      for (int i = 0; i < NX; ++i) v[e++] = 1.0;
      Eigen::Matrix<double, NX, NZ> jac;
      for (int k = 0; k < n_stages; ++k) {
        discretization_.DiscretizeWithJacobian(X(z, k), U(z, k), &jac);
        for (int i = 0; i < NX; ++i) {
          for (int j = 0; j < NZ; ++j) v[e++] = -jac(i, j);
          v[e++] = 1.0;
        }
      }
    };
    if (!dense) {
      problem_.hessian_rows.clear();
      problem_.hessian_cols.clear();
      return;
    }
    const bool exact = options_.hessian == HessianApproximation::kExact;
    problem_.hessian = [this, n_stages, exact](const ConstVectorRef& z, double s,
                                               const ConstVectorRef& lambda, VectorRef v) {
      int e = 0;
      const ResidualJacobians& rj = EvalResidualJacobians(z);
      for (int k = 0; k < n_stages; ++k) {
        const StageVector zk = Z(z, k);
        const Vector<double, NY>& r = rj.stage_r[static_cast<size_t>(k)];
        const Eigen::Matrix<double, NY, NZ>& jac = rj.stage_jac[static_cast<size_t>(k)];
        Eigen::Matrix<double, NZ, NZ> h = s * (jac.transpose() * w_.asDiagonal() * jac);
        if (exact) {
          const Vector<double, NY> wr = s * w_.cwiseProduct(r);
          h += EvalWeightedHessian<NZ, NY>(StageFunction(k), zk, wr);
          const StateVector mu = -lambda.template segment<NX>((k + 1) * NX);
          h += discretization_.WeightedHessian(X(z, k), U(z, k), mu);
        }
        for (const auto& [a, b] : stage_pattern_) v[e++] = h(a, b);
      }
      const StateVector xn = X(z, n_stages);
      const Vector<double, NYN>& r = rj.terminal_r;
      const Eigen::Matrix<double, NYN, NX>& jac_n = rj.terminal_jac;
      Eigen::Matrix<double, NX, NX> h = s * (jac_n.transpose() * w_n_.asDiagonal() * jac_n);
      if (exact) {
        const Vector<double, NYN> wr = s * w_n_.cwiseProduct(r);
        h += EvalWeightedHessian<NX, NYN>(TerminalFunction(), xn, wr);
      }
      for (const auto& [a, b] : terminal_pattern_) v[e++] = h(a, b);
    };
  }

  // The residuals and their Jacobians at one z: the gradient and the Hessian (which Ipopt
  // evaluates at the same point) share them. Keyed on z bitwise and on a generation count
  // that every change of the parameters or the model bumps.
  struct ResidualJacobians {
    Eigen::VectorXd z;
    long generation = -1;
    std::vector<Vector<double, NY>> stage_r;
    std::vector<Eigen::Matrix<double, NY, NZ>> stage_jac;
    Vector<double, NYN> terminal_r;
    Eigen::Matrix<double, NYN, NX> terminal_jac;
  };
  const ResidualJacobians& EvalResidualJacobians(const ConstVectorRef& z) const {
    ResidualJacobians& c = residual_cache_;
    if (c.generation == generation_ && c.z.size() == z.size() &&
        std::equal(z.data(), z.data() + z.size(), c.z.data()))
      return c;
    const int n_stages = num_stages();
    c.stage_r.resize(static_cast<size_t>(n_stages));
    c.stage_jac.resize(static_cast<size_t>(n_stages));
    for (int k = 0; k < n_stages; ++k)
      c.stage_r[static_cast<size_t>(k)] = EvalWithJacobian<NZ, NY>(
          StageFunction(k), Z(z, k), &c.stage_jac[static_cast<size_t>(k)]);
    c.terminal_r = EvalWithJacobian<NX, NYN>(TerminalFunction(), X(z, n_stages), &c.terminal_jac);
    c.z = z;
    c.generation = generation_;
    return c;
  }

  MultipleShootingOptions options_;
  ShootingDiscretization<Model> discretization_;
  NlpSolver solver_;
  NlpProblem problem_;
  mutable ResidualJacobians residual_cache_;
  long generation_ = 0;
  StateVector x_init_;
  InputVector u_guess_, u_lower_, u_upper_;
  std::vector<ParameterVector> params_;
  Vector<double, NY> w_;
  Vector<double, NYN> w_n_;
  NlpResult warm_;
  std::vector<std::pair<int, int>> stage_pattern_, terminal_pattern_;
};

}  // namespace spinner::optimization
