// Minco against truth: the optimality conditions it encodes (waypoints, continuity, boundary
// states), an independent dense solve of the same conditions built another way, closed-form
// single-piece solutions, the cost by quadrature, and optimality against perturbed admissible
// trajectories through the same waypoints at the same times.
#include "spinner/optimization/minco.h"

#include <cmath>
#include <random>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "spinner/optimization/banded_system.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::optimization {
namespace {

double Falling(int k, int q) {
  if (q > k) return 0.0;
  double f = 1.0;
  for (int m = k - q + 1; m <= k; ++m) f *= m;
  return f;
}

// d^q/dt^q of sum_k C(:, k) t^k, written out term by term (no Horner).
Eigen::Vector3d PolyDerivative(const Eigen::Matrix3Xd& c, double t, int q) {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  for (int k = q; k < c.cols(); ++k) v += Falling(k, q) * std::pow(t, k - q) * c.col(k);
  return v;
}

struct Problem {
  int s = 3;
  Eigen::Matrix3Xd head, tail, waypoints;
  Eigen::VectorXd durations;
};

Problem RandomProblem(int s, int m, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0), t(0.5, 2.0);
  Problem p;
  p.s = s;
  p.head = Eigen::Matrix3Xd::Zero(3, s);
  p.tail = Eigen::Matrix3Xd::Zero(3, s);
  for (int q = 0; q < s; ++q)
    for (int a = 0; a < 3; ++a) {
      p.head(a, q) = (q == 0 ? 3.0 : 1.0) * u(rng);
      p.tail(a, q) = (q == 0 ? 3.0 : 1.0) * u(rng);
    }
  p.waypoints = Eigen::Matrix3Xd::Zero(3, m - 1);
  for (int i = 0; i + 1 < m; ++i)
    for (int a = 0; a < 3; ++a) p.waypoints(a, i) = 3.0 * u(rng);
  p.durations.resize(m);
  for (int i = 0; i < m; ++i) p.durations[i] = t(rng);
  return p;
}

Minco Solve(const Problem& p) {
  Minco minco(p.s, static_cast<int>(p.durations.size()));
  minco.Generate(p.head, p.tail, p.waypoints, p.durations);
  return minco;
}

// Independent dense solve: raw monomial unknowns ordered power-major (x[k * M + i] is c_{i,k}),
// rows in another order (waypoints, then continuity, then boundary), FullPivLU.
std::vector<Eigen::Matrix3Xd> DenseSolve(const Problem& p) {
  const int s = p.s, n = 2 * s, m = static_cast<int>(p.durations.size()), dim = n * m;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(dim, dim);
  Eigen::MatrixXd b = Eigen::MatrixXd::Zero(dim, 3);
  auto col = [m](int piece, int k) { return k * m + piece; };
  int row = 0;
  for (int i = 0; i + 1 < m; ++i, ++row) {
    for (int k = 0; k < n; ++k) a(row, col(i, k)) = std::pow(p.durations[i], k);
    b.row(row) = p.waypoints.col(i).transpose();
  }
  for (int i = 0; i + 1 < m; ++i)
    for (int q = 0; q <= 2 * s - 2; ++q, ++row) {
      for (int k = q; k < n; ++k)
        a(row, col(i, k)) = Falling(k, q) * std::pow(p.durations[i], k - q);
      a(row, col(i + 1, q)) -= Falling(q, q);
    }
  for (int q = 0; q < s; ++q, ++row) {
    a(row, col(0, q)) = Falling(q, q);
    b.row(row) = p.head.col(q).transpose();
  }
  for (int q = 0; q < s; ++q, ++row) {
    for (int k = q; k < n; ++k)
      a(row, col(m - 1, k)) = Falling(k, q) * std::pow(p.durations[m - 1], k - q);
    b.row(row) = p.tail.col(q).transpose();
  }
  EXPECT_EQ(row, dim);
  const Eigen::MatrixXd x = a.fullPivLu().solve(b);
  std::vector<Eigen::Matrix3Xd> c(static_cast<size_t>(m), Eigen::Matrix3Xd::Zero(3, n));
  for (int i = 0; i < m; ++i)
    for (int k = 0; k < n; ++k) c[static_cast<size_t>(i)].col(k) = x.row(col(i, k)).transpose();
  return c;
}

// Every condition of the file comment of minco.h, relative to the problem's scale.
void ExpectOptimalityConditions(const Minco& minco, const Problem& p, double tol) {
  const int s = p.s, m = minco.num_pieces();
  for (int q = 0; q < s; ++q) {
    const Eigen::Matrix3Xd c0 = minco.coefficients(0);
    const Eigen::Matrix3Xd cl = minco.coefficients(m - 1);
    EXPECT_LT((PolyDerivative(c0, 0.0, q) - p.head.col(q)).norm(), tol) << "head " << q;
    EXPECT_LT((PolyDerivative(cl, p.durations[m - 1], q) - p.tail.col(q)).norm(), tol)
        << "tail " << q;
  }
  for (int i = 0; i + 1 < m; ++i) {
    const Eigen::Matrix3Xd ci = minco.coefficients(i), cn = minco.coefficients(i + 1);
    const double ti = p.durations[i];
    EXPECT_LT((PolyDerivative(ci, ti, 0) - p.waypoints.col(i)).norm(), tol) << "waypoint " << i;
    EXPECT_LT((PolyDerivative(cn, 0.0, 0) - p.waypoints.col(i)).norm(), tol) << "waypoint " << i;
    for (int q = 0; q <= 2 * s - 2; ++q) {
      const Eigen::Vector3d left = PolyDerivative(ci, ti, q), right = PolyDerivative(cn, 0.0, q);
      EXPECT_LT((left - right).norm(), tol * std::max(1.0, left.norm()))
          << "joint " << i << " derivative " << q;
    }
  }
}

// Gauss-Legendre nodes and weights on [-1, 1], 8 points (exact to degree 15).
constexpr double kGaussX[8] = {-0.9602898564975363, -0.7966664774136267, -0.5255324099163290,
                               -0.1834346424956498, 0.1834346424956498,  0.5255324099163290,
                               0.7966664774136267,  0.9602898564975363};
constexpr double kGaussW[8] = {0.1012285362903763, 0.2223810344533745, 0.3137066458778873,
                               0.3626837833783620, 0.3626837833783620, 0.3137066458778873,
                               0.2223810344533745, 0.1012285362903763};

double QuadratureCost(const Eigen::Matrix3Xd& c, double t, int s) {
  double j = 0.0;
  for (int g = 0; g < 8; ++g)
    j += 0.5 * t * kGaussW[g] * PolyDerivative(c, 0.5 * t * (kGaussX[g] + 1.0), s).squaredNorm();
  return j;
}

// The degree-(2s-1) Hermite interpolant on [0, t] of derivatives 0..s-1 at both ends.
Eigen::Matrix3Xd Hermite(const Eigen::Matrix3Xd& start, const Eigen::Matrix3Xd& end, double t) {
  const int s = static_cast<int>(start.cols()), n = 2 * s;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(n, n), b(n, 3);
  for (int q = 0; q < s; ++q) {
    for (int k = q; k < n; ++k) {
      a(q, k) = (k == q) ? Falling(q, q) : 0.0;
      a(s + q, k) = Falling(k, q) * std::pow(t, k - q);
    }
    b.row(q) = start.col(q).transpose();
    b.row(s + q) = end.col(q).transpose();
  }
  return a.fullPivLu().solve(b).transpose();
}

class MincoOrderTest : public ::testing::TestWithParam<int> {};
INSTANTIATE_TEST_SUITE_P(JerkAndSnap, MincoOrderTest, ::testing::Values(3, 4));

TEST_P(MincoOrderTest, MatchesIndependentDenseSolve) {
  const int s = GetParam();
  for (int m : {1, 2, 3, 7, 20}) {
    const Problem p = RandomProblem(s, m, 100u + static_cast<unsigned>(m));
    const Minco minco = Solve(p);
    const auto dense = DenseSolve(p);
    for (int i = 0; i < m; ++i) {
      const Eigen::Matrix3Xd c = minco.coefficients(i), d = dense[static_cast<size_t>(i)];
      EXPECT_LT((c - d).norm(), 1e-9 * d.norm()) << "M = " << m << ", piece " << i;
    }
  }
}

TEST_P(MincoOrderTest, MatchesDenseSolveWithUnequalDurations) {
  // Neighbouring durations alternate between 10 s and 1 s or 0.5 s (rho = 10 and 20).
  const int s = GetParam();
  Problem p = RandomProblem(s, 20, 31u);
  for (int i = 0; i < 20; ++i) p.durations[i] = (i % 2 == 0) ? 10.0 : (i % 4 == 1 ? 1.0 : 0.5);
  const Minco minco = Solve(p);
  const auto dense = DenseSolve(p);
  for (int i = 0; i < 20; ++i) {
    const Eigen::Matrix3Xd c = minco.coefficients(i), d = dense[static_cast<size_t>(i)];
    EXPECT_LT((c - d).norm(), 1e-11 * d.norm()) << "piece " << i;
  }
}

TEST_P(MincoOrderTest, SatisfiesOptimalityConditions) {
  const int s = GetParam();
  for (int m : {1, 2, 5, 30}) {
    const Problem p = RandomProblem(s, m, 7u * static_cast<unsigned>(m));
    ExpectOptimalityConditions(Solve(p), p, 1e-9);
  }
}

TEST_P(MincoOrderTest, ThousandPiecesSatisfyOptimalityConditions) {
  const int s = GetParam();
  const Problem p = RandomProblem(s, 1000, 4242u);
  const Minco minco = Solve(p);
  ExpectOptimalityConditions(minco, p, 1e-8);
  EXPECT_NEAR(minco.total_duration(), p.durations.sum(), 1e-9);
  // The highest derivative jumps at the joints (p^(2s-1) is free there): not C^{2s-1}.
  const Eigen::Matrix3Xd c0 = minco.coefficients(0), c1 = minco.coefficients(1);
  EXPECT_GT((PolyDerivative(c0, p.durations[0], 2 * s - 1) - PolyDerivative(c1, 0.0, 2 * s - 1))
                .norm(),
            1e-6);
}

TEST_P(MincoOrderTest, SinglePieceRestToRestIsTheClassicPolynomial) {
  // p(tau) = L * (10 tau^3 - 15 tau^4 + 6 tau^5) (jerk), L * (35 tau^4 - 84 tau^5 + 70 tau^6
  // - 20 tau^7) (snap), tau = t / T.
  const int s = GetParam();
  const double t = 2.5;
  const Eigen::Vector3d length(1.0, -2.0, 0.5);
  Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, s), tail = Eigen::Matrix3Xd::Zero(3, s);
  tail.col(0) = length;
  Minco minco(s, 1);
  minco.Generate(head, tail, Eigen::Matrix3Xd(3, 0), Eigen::VectorXd::Constant(1, t));
  const std::vector<double> unit = s == 3 ? std::vector<double>{0, 0, 0, 10, -15, 6}
                                          : std::vector<double>{0, 0, 0, 0, 35, -84, 70, -20};
  const Eigen::Matrix3Xd c = minco.coefficients(0);
  for (int k = 0; k < 2 * s; ++k)
    EXPECT_LT((c.col(k) - length * unit[static_cast<size_t>(k)] / std::pow(t, k)).norm(), 1e-12)
        << "k = " << k;
  // Peak speed at mid-time: 1.875 L / T (jerk), 2.1875 L / T (snap).
  EXPECT_NEAR(minco.Eval(0.5 * t, 1).norm(), (s == 3 ? 1.875 : 2.1875) * length.norm() / t, 1e-12);
}

TEST_P(MincoOrderTest, CostMatchesQuadrature) {
  const int s = GetParam();
  const Problem p = RandomProblem(s, 9, 77u);
  const Minco minco = Solve(p);
  double quad = 0.0, quad_eval = 0.0;
  for (int i = 0; i < minco.num_pieces(); ++i) {
    const double t = p.durations[i];
    const double piece = QuadratureCost(minco.coefficients(i), t, s);
    EXPECT_NEAR(minco.PieceCost(i), piece, 1e-10 * piece) << "piece " << i;
    quad += piece;
    // The same integral through Eval on the global clock.
    double start = 0.0;
    for (int j = 0; j < i; ++j) start += p.durations[j];
    for (int g = 0; g < 8; ++g)
      quad_eval += 0.5 * t * kGaussW[g] *
                   minco.Eval(start + 0.5 * t * (kGaussX[g] + 1.0), s).squaredNorm();
  }
  EXPECT_NEAR(minco.Cost(), quad, 1e-10 * quad);
  EXPECT_NEAR(minco.Cost(), quad_eval, 1e-9 * quad);
}

TEST_P(MincoOrderTest, CostIsBelowPerturbedAdmissibleTrajectories) {
  // Each perturbed trajectory is, piece by piece, the Hermite interpolant of the MINCO's own
  // joint states with derivatives 1..s-1 perturbed at random: C^{s-1}, through the same
  // waypoints at the same times, with the same head and tail. MINCO must cost less.
  const int s = GetParam();
  const int m = 6;
  const Problem p = RandomProblem(s, m, 2024u);
  const Minco minco = Solve(p);
  std::vector<double> starts(m, 0.0);
  for (int i = 1; i < m; ++i) starts[i] = starts[i - 1] + p.durations[i - 1];
  std::vector<Eigen::Matrix3Xd> joint(m + 1, Eigen::Matrix3Xd::Zero(3, s));
  joint[0] = p.head;
  joint[m] = p.tail;
  for (int i = 1; i < m; ++i)
    for (int q = 0; q < s; ++q) joint[i].col(q) = minco.Eval(starts[i], q);
  auto cost_of = [&](const std::vector<Eigen::Matrix3Xd>& states) {
    double j = 0.0;
    for (int i = 0; i < m; ++i)
      j += QuadratureCost(Hermite(states[i], states[i + 1], p.durations[i]), p.durations[i], s);
    return j;
  };
  const double j_minco = minco.Cost();
  ASSERT_NEAR(cost_of(joint), j_minco, 1e-9 * j_minco);  // the unperturbed Hermite is MINCO
  std::mt19937 rng(99);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double size = std::pow(10.0, -3.0 + 3.0 * (trial % 4) / 3.0);  // 1e-3 .. 1
    std::vector<Eigen::Matrix3Xd> perturbed = joint;
    for (int i = 1; i < m; ++i)
      for (int q = 1; q < s; ++q)
        for (int a = 0; a < 3; ++a) perturbed[i](a, q) += size * n01(rng);
    EXPECT_LT(j_minco, cost_of(perturbed)) << "trial " << trial << ", size " << size;
  }
}

TEST_P(MincoOrderTest, ReusedObjectMatchesFreshSolve) {
  const int s = GetParam();
  Minco reused(s, 4);
  for (unsigned seed : {1u, 2u, 3u}) {
    const Problem p = RandomProblem(s, 4, seed);
    reused.Generate(p.head, p.tail, p.waypoints, p.durations);
    const Minco fresh = Solve(p);
    for (int i = 0; i < 4; ++i)
      EXPECT_EQ(Eigen::Matrix3Xd(reused.coefficients(i)), Eigen::Matrix3Xd(fresh.coefficients(i)));
  }
  reused.Reset(9);
  const Problem p = RandomProblem(s, 9, 5u);
  reused.Generate(p.head, p.tail, p.waypoints, p.durations);
  ExpectOptimalityConditions(reused, p, 1e-9);
}

TEST_P(MincoOrderTest, EvalClampsAndLocatesPieces) {
  const int s = GetParam();
  const Problem p = RandomProblem(s, 3, 11u);
  const Minco minco = Solve(p);
  EXPECT_EQ(minco.Eval(-1.0, 0), minco.Eval(0.0, 0));
  EXPECT_LT((minco.Eval(0.0, 1) - p.head.col(1)).norm(), 1e-12);
  EXPECT_LT((minco.Eval(minco.total_duration() + 5.0, 0) - p.tail.col(0)).norm(), 1e-9);
  EXPECT_LT((minco.Eval(p.durations[0], 0) - p.waypoints.col(0)).norm(), 1e-9);
  EXPECT_EQ(minco.Eval(0.3, 2 * s), Eigen::Vector3d::Zero());
  const MincoSample sample = minco.EvalSample(0.7);
  EXPECT_EQ(sample.acceleration, minco.Eval(0.7, 2));
  EXPECT_EQ(sample.snap, minco.Eval(0.7, 4));
  EXPECT_DOUBLE_EQ(minco.duration(2), p.durations[2]);
}

TEST(MincoTest, BadInputsAreNamed) {
  EXPECT_MESSAGE(Minco(5), "order is 5", "3 (minimum jerk) or 4 (minimum snap)");
  EXPECT_MESSAGE(Minco(3, 0), "num_pieces is 0");
  Minco minco(3, 3);
  EXPECT_MESSAGE(minco.Eval(0.0, 0), "Eval", "Generate");
  const Problem p = RandomProblem(3, 3, 1u);
  EXPECT_MESSAGE(minco.Generate(p.head.leftCols(2), p.tail, p.waypoints, p.durations),
                 "head has 2 columns", "order = 3");
  EXPECT_MESSAGE(minco.Generate(p.head, Eigen::Matrix3Xd::Zero(3, 4), p.waypoints, p.durations),
                 "tail has 4 columns");
  EXPECT_MESSAGE(minco.Generate(p.head, p.tail, p.waypoints.leftCols(1), p.durations),
                 "waypoints has 1 columns", "num_pieces - 1 = 2");
  EXPECT_MESSAGE(minco.Generate(p.head, p.tail, p.waypoints, p.durations.head(2)),
                 "durations has 2 entries", "num_pieces = 3");
  Eigen::VectorXd t = p.durations;
  t[2] = 0.0;
  EXPECT_MESSAGE(minco.Generate(p.head, p.tail, p.waypoints, t), "durations[2] is 0", "> 0");
  t[2] = -1.0;
  EXPECT_MESSAGE(minco.Generate(p.head, p.tail, p.waypoints, t), "durations[2] is -1");
  t[2] = std::nan("");
  EXPECT_MESSAGE(minco.Generate(p.head, p.tail, p.waypoints, t), "durations[2] is nan");
  Eigen::Matrix3Xd w = p.waypoints;
  w(1, 1) = std::nan("");
  EXPECT_MESSAGE(minco.Generate(p.head, p.tail, w, p.durations), "waypoints(1, 1) is nan");
  Eigen::Matrix3Xd h = p.head;
  h(2, 0) = INFINITY;
  EXPECT_MESSAGE(minco.Generate(h, p.tail, p.waypoints, p.durations), "head(2, 0) is inf");
  EXPECT_FALSE(minco.solved());
  minco.Generate(p.head, p.tail, p.waypoints, p.durations);
  EXPECT_TRUE(minco.solved());
  EXPECT_MESSAGE(minco.Eval(std::nan(""), 0), "t is nan");
  EXPECT_MESSAGE(minco.Eval(0.0, -1), "derivative_order is -1");
  EXPECT_MESSAGE(minco.coefficients(3), "piece 3 not in [0, 3)");
}

TEST(BandedSystemTest, MatchesDenseSolve) {
  constexpr int kL = 2, kU = 3, n = 17;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  BandedSystem<kL, kU> banded(n);
  Eigen::MatrixXd dense = Eigen::MatrixXd::Zero(n, n);
  for (int i = 0; i < n; ++i)
    for (int j = std::max(0, i - kL); j <= std::min(n - 1, i + kU); ++j) {
      const double v = u(rng) + (i == j ? 8.0 : 0.0);
      banded(i, j) = v;
      dense(i, j) = v;
    }
  Eigen::Matrix<double, n, 2, Eigen::RowMajor> b = Eigen::Matrix<double, n, 2>::Random();
  const Eigen::MatrixXd x = dense.fullPivLu().solve(Eigen::MatrixXd(b));
  banded.Factorize();
  banded.Solve<2>(b.data());
  EXPECT_LT((Eigen::MatrixXd(b) - x).norm(), 1e-13 * x.norm());
}

TEST(BandedSystemTest, ZeroPivotIsReported) {
  BandedSystem<1, 1> banded(3);
  banded(0, 0) = 1.0;
  banded(0, 1) = 1.0;
  banded(1, 0) = 1.0;
  banded(1, 1) = 1.0;  // leading 2x2 minor singular
  banded(2, 2) = 1.0;
  EXPECT_MESSAGE(banded.Factorize(), "pivot 1");
  using Tridiagonal = BandedSystem<1, 1>;
  EXPECT_MESSAGE(Tridiagonal(0), "n is 0");
}

}  // namespace
}  // namespace spinner::optimization
