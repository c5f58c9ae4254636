#pragma once
/// @file
/// A direct-multiple-shooting optimal control problem on top of NlpSolver.
///
/// @verbatim
///   minimize   sum_{k<N} 1/2 |x_k - xref_k|_Q^2 + 1/2 |u_k - uref_k|_R^2 + 1/2 |x_N - xref_N|_P^2
///   subject to x_0 = x_init,  x_{k+1} - F(x_k, u_k) = 0,  u_lower <= u_k <= u_upper
/// @endverbatim
/// F is `substeps` RK4 steps of the model's continuous dynamics over dt (u held constant).
/// Q, R, P are diagonal (weight vectors).
///
/// The model is written once, templated on the scalar:
/// @code
///   struct Model {
///     static constexpr int NX = 2, NU = 1;
///     template <class T>
///     Vector<T, NX> Dynamics(const Vector<T, NX>& x, const Vector<T, NU>& u) const;
///   };
/// @endcode
/// Dynamics is evaluated with T = double and with T = Eigen::AutoDiffScalar of a fixed-size
/// derivative vector Matrix<double, NX+NU, 1> (write constants as plain doubles or T(c)).
///
/// NLP layout: z = [x_0, u_0, x_1, u_1, ..., x_{N-1}, u_{N-1}, x_N]; constraint blocks
/// g = [x_0; x_1 - F(x_0,u_0); ...; x_N - F(x_{N-1},u_{N-1})]. The Jacobian lists, per stage,
/// the dense NX x (NX+NU) block -[dF/dx dF/du] and the NX diagonal entries of +I only.
/// Hessian: Gauss-Newton (the cost's exact, diagonal Hessian; constraint curvature dropped),
/// Ipopt's limited-memory quasi-Newton, or exact (nested AutoDiff; per stage the lower
/// triangle of the dense (NX+NU)^2 block of the Lagrangian, plus the terminal diagonal).

#include <algorithm>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/optimization/nlp.h"
#include "spinner/optimization/shooting_discretization.h"

namespace spinner::optimization {

enum class HessianApproximation {
  kGaussNewton,  ///< cost Hessian only (default; exact for linear dynamics)
  kQuasiNewton,  ///< Ipopt limited-memory BFGS (no hessian callback)
  kExact,        ///< cost Hessian + constraint curvature by nested (forward-over-forward) AutoDiff
};

struct MultipleShootingOptions {
  int num_stages = 20;  ///< N
  double dt = 0.05;     ///< stage duration [s]
  int substeps = 1;     ///< RK4 steps per stage
  HessianApproximation hessian = HessianApproximation::kGaussNewton;
  NlpSolverOptions solver;
  /// Throws std::invalid_argument naming the bad field.
  void Validate() const;
};

namespace internal {
/// The NLP sparsity of the layout described in the file comment.
/// `exact_hessian` lists per stage the lower triangle of its (nx+nu) block, else the diagonal;
/// the terminal state's Hessian is its diagonal, or with `dense_terminal` (and exact_hessian)
/// the lower triangle of its nx block.
void BuildShootingStructure(int nx, int nu, int num_stages, bool exact_hessian,
                            NlpProblem* problem, bool dense_terminal = false);
/// Shifts a solution by `stages` stages in place (> 0, may be fractional): every stage's
/// states and inputs (and their bound multipliers, and the dynamics multipliers) become the
/// linear interpolation of the old ones at k + stages, held at the last stage past the end.
/// `stages` = 1 is the classic shift (stage k <- k+1, last stage repeated).
void ShiftShootingSolution(int nx, int nu, int num_stages, NlpResult* result,
                           double stages = 1.0);
}  // namespace internal

template <class Model>
class MultipleShootingOcp {
 public:
  static constexpr int NX = Model::NX;
  static constexpr int NU = Model::NU;
  static constexpr int NZ = NX + NU;
  using StateVector = Vector<double, NX>;
  using InputVector = Vector<double, NU>;

  struct Result {
    NlpResult nlp;
    std::vector<StateVector> x;  ///< [N+1]
    std::vector<InputVector> u;  ///< [N]
  };

  explicit MultipleShootingOcp(const Model& model = Model(),
                               const MultipleShootingOptions& options = {})
      : options_((options.Validate(), options)),
        discretization_(model, options_.dt, options_.substeps),
        solver_(options.solver) {
    const int n_stages = options_.num_stages;
    x_init_.setZero();
    xref_.assign(static_cast<size_t>(n_stages + 1), StateVector::Zero());
    uref_.assign(static_cast<size_t>(n_stages), InputVector::Zero());
    q_.setOnes();
    p_.setOnes();
    r_.setOnes();
    u_lower_.setConstant(-std::numeric_limits<double>::infinity());
    u_upper_.setConstant(std::numeric_limits<double>::infinity());
    BuildProblem();
  }
  MultipleShootingOcp(const MultipleShootingOcp&) = delete;
  MultipleShootingOcp& operator=(const MultipleShootingOcp&) = delete;

  int num_stages() const { return options_.num_stages; }
  const MultipleShootingOptions& options() const { return options_; }
  const NlpProblem& problem() const { return problem_; }

  void SetInitialState(const StateVector& x_init) { x_init_ = x_init; }
  /// k in [0, N); k == N sets the terminal reference (uref ignored).
  void SetReference(int k, const StateVector& xref, const InputVector& uref = InputVector::Zero()) {
    if (k < 0 || k > num_stages())
      throw std::out_of_range("SetReference: stage " + std::to_string(k) + " not in [0, " +
                              std::to_string(num_stages()) + "]");
    xref_[static_cast<size_t>(k)] = xref;
    if (k < num_stages()) uref_[static_cast<size_t>(k)] = uref;
  }
  /// Diagonals of Q (stage state), R (stage input), P (terminal state); must be >= 0.
  void SetWeights(const StateVector& q, const InputVector& r, const StateVector& p) {
    if ((q.array() < 0).any() || (r.array() < 0).any() || (p.array() < 0).any() ||
        !q.allFinite() || !r.allFinite() || !p.allFinite())
      throw std::invalid_argument("SetWeights: weights must be finite and >= 0");
    q_ = q;
    r_ = r;
    p_ = p;
  }
  void SetInputBounds(const InputVector& lower, const InputVector& upper) {
    if ((lower.array() > upper.array()).any() || lower.hasNaN() || upper.hasNaN())
      throw std::invalid_argument("SetInputBounds: lower > upper or NaN");
    u_lower_ = lower;
    u_upper_ = upper;
  }

  /// F(x, u): `substeps` RK4 steps over dt (see ShootingDiscretization).
  template <class T>
  Vector<T, NX> Discretize(const Vector<T, NX>& x, const Vector<T, NU>& u) const {
    return discretization_.template Discretize<T>(x, u);
  }
  /// F(x, u) and its Jacobian [dF/dx dF/du] by forward AutoDiff.
  StateVector DiscretizeWithJacobian(const StateVector& x, const InputVector& u,
                                     Eigen::Matrix<double, NX, NZ>* jacobian) const {
    return discretization_.DiscretizeWithJacobian(x, u, jacobian);
  }
  /// Hessian of w^T F(x, u) with respect to (x, u), by forward-over-forward AutoDiff.
  Eigen::Matrix<double, NZ, NZ> DiscretizeWeightedHessian(const StateVector& x,
                                                          const InputVector& u,
                                                          const StateVector& w) const {
    return discretization_.WeightedHessian(x, u, w);
  }

  /// Solves; uses the pending ShiftWarmStart() start if any, else a cold start
  /// (all states x_init, inputs uref clamped to the bounds).
  Result Solve() {
    problem_.g_lower.head<NX>() = x_init_;
    problem_.g_upper.head<NX>() = x_init_;
    for (int k = 0; k < num_stages(); ++k) {
      problem_.x_lower.template segment<NU>(k * NZ + NX) = u_lower_;
      problem_.x_upper.template segment<NU>(k * NZ + NX) = u_upper_;
      problem_.x_initial.template segment<NX>(k * NZ) = x_init_;
      problem_.x_initial.template segment<NU>(k * NZ + NX) =
          uref_[static_cast<size_t>(k)].cwiseMax(u_lower_).cwiseMin(u_upper_);
    }
    problem_.x_initial.template tail<NX>() = x_init_;
    Result out;
    if (has_warm_) {
      warm_.x.template head<NX>() = x_init_;
      for (int k = 0; k < num_stages(); ++k) {  // keep the shifted inputs inside the bounds
        auto uk = warm_.x.template segment<NU>(k * NZ + NX);
        uk = uk.cwiseMax(u_lower_).cwiseMin(u_upper_);
      }
      out.nlp = solver_.Solve(problem_, &warm_);
      has_warm_ = false;
    } else {
      out.nlp = solver_.Solve(problem_);
    }
    if (out.nlp.x.size() == problem_.num_variables) {
      for (int k = 0; k <= num_stages(); ++k) out.x.push_back(out.nlp.x.template segment<NX>(k * NZ));
      for (int k = 0; k < num_stages(); ++k)
        out.u.push_back(out.nlp.x.template segment<NU>(k * NZ + NX));
      last_ = out.nlp;
      has_last_ = true;
    }
    return out;
  }

  /// Makes the next Solve start from the last solution shifted by one stage (primal and
  /// dual). Returns false (and does nothing) if there is no previous solution.
  bool ShiftWarmStart() {
    if (!has_last_) return false;
    warm_ = last_;
    internal::ShiftShootingSolution(NX, NU, num_stages(), &warm_);
    has_warm_ = true;
    return true;
  }

 private:
  StateVector X(const ConstVectorRef& z, int k) const { return z.template segment<NX>(k * NZ); }
  InputVector U(const ConstVectorRef& z, int k) const {
    return z.template segment<NU>(k * NZ + NX);
  }

  void BuildProblem() {
    internal::BuildShootingStructure(NX, NU, num_stages(),
                                     options_.hessian == HessianApproximation::kExact, &problem_);
    const int n_stages = num_stages();
    problem_.objective = [this, n_stages](const ConstVectorRef& z) {
      double f = 0.0;
      for (int k = 0; k < n_stages; ++k) {
        const StateVector dx = X(z, k) - xref_[static_cast<size_t>(k)];
        const InputVector du = U(z, k) - uref_[static_cast<size_t>(k)];
        f += 0.5 * (dx.cwiseProduct(q_).dot(dx) + du.cwiseProduct(r_).dot(du));
      }
      const StateVector dx = X(z, n_stages) - xref_[static_cast<size_t>(n_stages)];
      return f + 0.5 * dx.cwiseProduct(p_).dot(dx);
    };
    problem_.gradient = [this, n_stages](const ConstVectorRef& z, VectorRef g) {
      for (int k = 0; k < n_stages; ++k) {
        g.template segment<NX>(k * NZ) = q_.cwiseProduct(X(z, k) - xref_[static_cast<size_t>(k)]);
        g.template segment<NU>(k * NZ + NX) =
            r_.cwiseProduct(U(z, k) - uref_[static_cast<size_t>(k)]);
      }
      g.template segment<NX>(n_stages * NZ) =
          p_.cwiseProduct(X(z, n_stages) - xref_[static_cast<size_t>(n_stages)]);
    };
    problem_.constraints = [this, n_stages](const ConstVectorRef& z, VectorRef g) {
      g.template head<NX>() = X(z, 0);
      for (int k = 0; k < n_stages; ++k)
        g.template segment<NX>((k + 1) * NX) =
            X(z, k + 1) - Discretize<double>(X(z, k), U(z, k));
    };
    // Order (BuildShootingStructure): NX initial-state ones; then per stage k and row i,
    // NZ entries -dF_i/d(x_k,u_k) followed by the +1 on x_{k+1,i}.
    problem_.jacobian = [this, n_stages](const ConstVectorRef& z, VectorRef v) {
      int e = 0;
      for (int i = 0; i < NX; ++i) v[e++] = 1.0;
      Eigen::Matrix<double, NX, NZ> jac;
      for (int k = 0; k < n_stages; ++k) {
        DiscretizeWithJacobian(X(z, k), U(z, k), &jac);
        for (int i = 0; i < NX; ++i) {
          for (int j = 0; j < NZ; ++j) v[e++] = -jac(i, j);
          v[e++] = 1.0;
        }
      }
    };
    if (options_.hessian == HessianApproximation::kGaussNewton) {
      // Diagonal: H(j, j) = obj_factor * weight of variable j.
      problem_.hessian = [this, n_stages](const ConstVectorRef&, double s, const ConstVectorRef&,
                                          VectorRef v) {
        for (int k = 0; k < n_stages; ++k) {
          v.template segment<NX>(k * NZ) = s * q_;
          v.template segment<NU>(k * NZ + NX) = s * r_;
        }
        v.template segment<NX>(n_stages * NZ) = s * p_;
      };
    } else if (options_.hessian == HessianApproximation::kExact) {
      // Per stage: lower triangle (row-major) of obj_factor * diag(q, r) - Hess(lambda_{k+1}^T F).
      problem_.hessian = [this, n_stages](const ConstVectorRef& z, double s,
                                          const ConstVectorRef& lambda, VectorRef v) {
        int e = 0;
        for (int k = 0; k < n_stages; ++k) {
          const StateVector w = -lambda.template segment<NX>((k + 1) * NX);
          Eigen::Matrix<double, NZ, NZ> h = DiscretizeWeightedHessian(X(z, k), U(z, k), w);
          h.diagonal().template head<NX>() += s * q_;
          h.diagonal().template tail<NU>() += s * r_;
          for (int a = 0; a < NZ; ++a)
            for (int b = 0; b <= a; ++b) v[e++] = h(a, b);
        }
        v.template tail<NX>() = s * p_;
      };
    } else {
      problem_.hessian_rows.clear();
      problem_.hessian_cols.clear();
    }
  }

  MultipleShootingOptions options_;
  ShootingDiscretization<Model> discretization_;
  NlpSolver solver_;
  NlpProblem problem_;
  StateVector x_init_, q_, p_;
  InputVector r_, u_lower_, u_upper_;
  std::vector<StateVector> xref_;
  std::vector<InputVector> uref_;
  NlpResult last_, warm_;
  bool has_last_ = false, has_warm_ = false;
};

}  // namespace spinner::optimization
