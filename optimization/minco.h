#pragma once
/// @file
/// Minco: minimum-jerk (s = 3) and minimum-snap (s = 4) piecewise-polynomial trajectories in
/// 3-D through fixed waypoints at fixed times, the MINCO class of Wang et al. 2022,
/// "Geometrically constrained trajectory optimization for multicopters" (GCOPTER), Sec. IV.
///
/// Problem. Given M >= 1 durations T_i > 0, M - 1 intermediate waypoints q_i, a head state
/// (p, v, a[, j]) and a tail state of s columns each, find p: [0, sum T_i] -> R^3 minimizing
/// @code
///   J = integral_0^{sum T} |p^(s)(t)|^2 dt
///   s.t. p^(j)(0) = head_j, p^(j)(T_sum) = tail_j          j = 0..s-1
///        p(t_i) = q_i at the joints t_i = T_0 + ... + T_i    i = 0..M-2
/// @endcode
/// Its unique solution (Wang et al., Thm. 2) is, on each piece, a polynomial of degree 2s - 1
/// (the Euler-Lagrange equation p^(2s) = 0) that is C^{2s-2} at every joint; p^(2s-1) jumps
/// there. Piece i, in its local time t in [0, T_i]:
/// @code
///   p_i(t) = sum_{k=0}^{2s-1} c_{i,k} t^k                 (c_{i,k} in R^3: coefficients(i))
/// @endcode
///
/// Linear system. The solver works on the normalized coefficients d_{i,k} = c_{i,k} T_i^k
/// (p_i = sum_k d_{i,k} tau^k with tau = t / T_i), which keeps the matrix free of powers of
/// T. With F(k, q) = k! / (k - q)! and rho_i = T_i / T_{i+1}, the 2sM conditions are, in the
/// order of the rows (each scaled so that its entries are integers or powers of rho):
/// @code
///   head, q = 0..s-1:          q! d_{0,q}                                  = T_0^q head_q
///   joint i = 0..M-2:
///     q = s..2s-2 (s-1 rows):  sum_{k>=q} F(k,q) d_{i,k} - rho_i^q q! d_{i+1,q} = 0
///     position (1 row):        sum_k d_{i,k}                               = q_i
///     q = 0..s-1   (s rows):   sum_{k>=q} F(k,q) d_{i,k} - rho_i^q q! d_{i+1,q} = 0
///   tail, q = s-1..0 (s rows): sum_{k>=q} F(k,q) d_{M-1,k}                 = T_{M-1}^q tail_q
/// @endcode
/// Unknowns are ordered piece by piece, x = [d_{0,0..2s-1}, d_{1,0..2s-1}, ...], and the three
/// axes are three right-hand sides of one matrix. The diagonal of row r is a term of that row
/// (head q -> d_{0,q}; joint rows -> d_{i,s..2s-1} then d_{i+1,0..s-1}; tail row m -> d_{M-1,s+m}),
/// and the matrix is banded with
/// @code
///   lower bandwidth 2s  (the continuity row of order q reaches back to d_{i,q}),
///   upper bandwidth 2s  (the continuity row of order s+m reaches forward to d_{i+1,s+m}),
/// @endcode
/// 6 and 6 for s = 3, 8 and 8 for s = 4. Banded LU (banded_system.h) then costs
/// O(M s^3) time and O(M s^2) memory, without fill.
///
/// Why no pivoting is needed. Elimination without pivoting succeeds iff every leading principal
/// minor is nonsingular, i.e. iff the homogeneous system truncated after row r (unknowns after
/// column r set to zero) has only the zero solution, for every r. For this row order:
///  - within the head rows, and within the s continuity rows of orders 0..s-1 of a joint, the
///    new rows are triangular in their new unknowns (q! d_{.,q} alone), so they add nothing;
///  - within the s-1 higher continuity rows of joint i, the truncated piece i has degree s+m
///    and the rows force p_i^(s)..p_i^(s+m) to vanish at T_i, hence d_{i,s..s+m} = 0 (back
///    substitution from the top coefficient); likewise nothing is added;
///  - at every other cut (after a position row, or after m tail rows of orders s-1..s-m while
///    the last piece has degree s+m-1) the truncated p is a C^{2s-2} spline, zero at every
///    joint included, with zero head, and at the cut end tau_e either p^(s..2s-2) = p = 0, or
///    p^(s-1..s-m) = 0 and p^(q) = 0 for q >= s+m. Integrating by parts s times,
///    @code
///      integral |p^(s)|^2 = sum_{k=0}^{s-1} (-1)^k [p^(s+k) . p^(s-1-k)] at 0, the joints, tau_e
///    @endcode
///    (p^(2s) = 0 on every piece), and every bracket vanishes: at 0 by the head, at a joint
///    because p^(0..2s-2) are continuous and the jump of p^(2s-1) meets p = 0, at tau_e by the
///    conditions just listed. So p^(s) = 0, p is one polynomial of degree < s, and the zero
///    head makes it zero.
/// The pivots are nonzero in exact arithmetic. The entries are O(1) except the rho^q terms
/// (q <= 2s-2), so badly unequal neighbouring durations (rho far from 1) degrade the
/// conditioning, as they do the problem's. Measured against a fully pivoted dense solve of the
/// monomial system (tests/optimization/minco_test.cc): relative coefficient error below 1e-12
/// for neighbouring ratios rho up to 20 and durations up to 10 s.
///
/// Cost in closed form, per piece (k, l = s..2s-1):
/// @code
///   J_i = sum_{k,l} F(k,s) F(l,s) (c_{i,k} . c_{i,l}) T_i^{k+l-2s+1} / (k + l - 2s + 1)
/// @endcode
///
/// Allocation: the constructor and Reset(M) allocate; Generate, Eval, EvalSample and Cost do not,
/// so one object solves repeatedly without touching the heap.

#include <vector>

#include <Eigen/Core>

#include "spinner/optimization/banded_system.h"

namespace spinner::optimization {

/// Position and its first four derivatives at one time, all in the frame of the waypoints.
struct MincoSample {
  Eigen::Vector3d position = Eigen::Vector3d::Zero();      ///< m
  Eigen::Vector3d velocity = Eigen::Vector3d::Zero();      ///< m/s
  Eigen::Vector3d acceleration = Eigen::Vector3d::Zero();  ///< m/s^2
  Eigen::Vector3d jerk = Eigen::Vector3d::Zero();          ///< m/s^3
  Eigen::Vector3d snap = Eigen::Vector3d::Zero();          ///< m/s^4
};

class Minco {
 public:
  /// order s = 3 (minimum jerk, degree-5 pieces) or 4 (minimum snap, degree-7 pieces);
  /// num_pieces M >= 1. Throws std::invalid_argument naming the bad argument.
  explicit Minco(int order, int num_pieces = 1);

  /// Sets the number of pieces and allocates for it; forgets any solution. Throws for M < 1.
  void Reset(int num_pieces);

  /// Solves for the trajectory. head and tail are 3 x s, column q the q-th derivative at the
  /// start (end); waypoints is 3 x (M-1), the intermediate points in order; durations has M
  /// entries T_i > 0 [s]. Throws std::invalid_argument naming the argument and the index of a
  /// wrong size, a non-finite entry or a non-positive duration (the object is then unsolved).
  /// Does not allocate.
  void Generate(const Eigen::Ref<const Eigen::Matrix3Xd>& head,
                const Eigen::Ref<const Eigen::Matrix3Xd>& tail,
                const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
                const Eigen::Ref<const Eigen::VectorXd>& durations);

  int order() const { return order_; }
  int num_pieces() const { return num_pieces_; }
  /// 2s: coefficients per piece and axis.
  int num_coefficients() const { return 2 * order_; }
  bool solved() const { return solved_; }

  /// T_i [s] and sum T_i (of the last Generate).
  double duration(int piece) const;
  double total_duration() const { return total_duration_; }

  /// Piece i's coefficients, 3 x 2s: column k multiplies t^k, t the piece's local time.
  Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> coefficients(int piece) const;

  /// The derivative of order r >= 0 at time t in [0, total_duration()] from the start (t
  /// outside is clamped to it; orders >= 2s give zero). At a joint the later piece is used.
  /// Throws std::logic_error if unsolved, std::invalid_argument for NaN t or r < 0.
  Eigen::Vector3d Eval(double t, int derivative_order) const;
  /// Position through snap at t (as Eval, for r = 0..4).
  MincoSample EvalSample(double t) const;

  /// J = integral of |p^(s)|^2 over the whole trajectory, in closed form (file comment).
  double Cost() const;
  /// The piece's share J_i of Cost().
  double PieceCost(int piece) const;

 private:
  template <int S>
  void Solve(BandedSystem<2 * S, 2 * S>* system, const Eigen::Ref<const Eigen::Matrix3Xd>& head,
             const Eigen::Ref<const Eigen::Matrix3Xd>& tail,
             const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
             const Eigen::Ref<const Eigen::VectorXd>& durations);
  void RequireSolved(const char* who) const;
  void CheckPiece(const char* who, int piece) const;
  // Index of the piece holding t and t's local time in it.
  int Locate(double t, double* local_t) const;

  int order_ = 3;
  int num_pieces_ = 0;
  bool solved_ = false;
  double total_duration_ = 0.0;
  BandedSystem<6, 6> system3_;
  BandedSystem<8, 8> system4_;
  std::vector<double> durations_;  // [M]
  std::vector<double> starts_;     // [M] start time of each piece
  std::vector<double> coeffs_;     // [M * 2s * 3]: piece i, power k, axis a at (i*2s + k)*3 + a
};

}  // namespace spinner::optimization
