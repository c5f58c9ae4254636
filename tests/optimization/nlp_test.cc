#include "spinner/optimization/nlp.h"

#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace spinner::optimization {
namespace {

// Hock-Schittkowski 71 (Ipopt's example): min x0 x3 (x0 + x1 + x2) + x2
// s.t. x0 x1 x2 x3 >= 25, sum x_i^2 = sum_sq, 1 <= x <= 5; start (1, 5, 5, 1).
NlpProblem Hs71(double sum_sq = 40.0) {
  NlpProblem p;
  p.num_variables = 4;
  p.num_constraints = 2;
  p.x_lower = Eigen::VectorXd::Constant(4, 1.0);
  p.x_upper = Eigen::VectorXd::Constant(4, 5.0);
  p.g_lower = Eigen::Vector2d(25.0, sum_sq);
  p.g_upper = Eigen::Vector2d(std::numeric_limits<double>::infinity(), sum_sq);
  p.x_initial = Eigen::Vector4d(1.0, 5.0, 5.0, 1.0);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j) {
      p.jacobian_rows.push_back(i);
      p.jacobian_cols.push_back(j);
    }
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j <= i; ++j) {
      p.hessian_rows.push_back(i);
      p.hessian_cols.push_back(j);
    }
  p.objective = [](const ConstVectorRef& x) { return x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]; };
  p.gradient = [](const ConstVectorRef& x, VectorRef g) {
    g[0] = x[3] * (2 * x[0] + x[1] + x[2]);
    g[1] = x[0] * x[3];
    g[2] = x[0] * x[3] + 1;
    g[3] = x[0] * (x[0] + x[1] + x[2]);
  };
  p.constraints = [](const ConstVectorRef& x, VectorRef g) {
    g[0] = x[0] * x[1] * x[2] * x[3];
    g[1] = x.squaredNorm();
  };
  p.jacobian = [](const ConstVectorRef& x, VectorRef v) {
    v[0] = x[1] * x[2] * x[3];
    v[1] = x[0] * x[2] * x[3];
    v[2] = x[0] * x[1] * x[3];
    v[3] = x[0] * x[1] * x[2];
    for (int j = 0; j < 4; ++j) v[4 + j] = 2 * x[j];
  };
  // Lower triangle, row-major: (0,0) (1,0) (1,1) (2,0) (2,1) (2,2) (3,0) ... (3,3).
  p.hessian = [](const ConstVectorRef& x, double s, const ConstVectorRef& l, VectorRef v) {
    v[0] = s * 2 * x[3] + 2 * l[1];
    v[1] = s * x[3] + l[0] * x[2] * x[3];
    v[2] = 2 * l[1];
    v[3] = s * x[3] + l[0] * x[1] * x[3];
    v[4] = l[0] * x[0] * x[3];
    v[5] = 2 * l[1];
    v[6] = s * (2 * x[0] + x[1] + x[2]) + l[0] * x[1] * x[2];
    v[7] = s * x[0] + l[0] * x[0] * x[2];
    v[8] = s * x[0] + l[0] * x[0] * x[1];
    v[9] = 2 * l[1];
  };
  return p;
}

TEST(NlpSolverTest, Hs71MatchesKnownOptimum) {
  NlpSolver solver;
  const NlpResult r = solver.Solve(Hs71());
  ASSERT_EQ(r.status, NlpStatus::kSolved) << r.message;
  EXPECT_NEAR(r.objective, 17.0140173, 1e-6);
  EXPECT_NEAR(r.x[0], 1.0, 1e-6);
  EXPECT_NEAR(r.x[1], 4.7429994, 1e-6);
  EXPECT_NEAR(r.x[2], 3.8211503, 1e-6);
  EXPECT_NEAR(r.x[3], 1.3794082, 1e-6);
  // KKT stationarity with Ipopt's sign convention: grad f + J^T lambda - z_L + z_U = 0.
  NlpProblem p = Hs71();
  Eigen::VectorXd grad(4), jac(8);
  p.gradient(r.x, grad);
  p.jacobian(r.x, jac);
  Eigen::Matrix<double, 2, 4> J = Eigen::Map<Eigen::Matrix<double, 4, 2>>(jac.data()).transpose();
  const Eigen::VectorXd residual = grad + J.transpose() * r.lambda - r.z_lower + r.z_upper;
  EXPECT_LT(residual.norm(), 1e-6);
  EXPECT_GT(r.z_lower[0], 0.1);  // x0 = 1 is an active lower bound
  EXPECT_GT(r.iterations, 0);
  EXPECT_GT(r.solve_time_ms, 0.0);
}

TEST(NlpSolverTest, EqualityQpMatchesClosedFormKkt) {
  // min 1/2 x^T Q x + c^T x  s.t.  A x = b. KKT: [Q A^T; A 0] [x; lambda] = [-c; b].
  Eigen::Matrix4d Q;
  Q << 4, 1, 0, 0,  //
      1, 3, 0.5, 0,  //
      0, 0.5, 2, 0,  //
      0, 0, 0, 1;
  const Eigen::Vector4d c(1, -2, 0.5, 3);
  Eigen::Matrix<double, 2, 4> A;
  A << 1, 1, 1, 1,  //
      1, -1, 2, 0;
  const Eigen::Vector2d b(1, 0.5);

  NlpProblem p;
  p.num_variables = 4;
  p.num_constraints = 2;
  const double inf = std::numeric_limits<double>::infinity();
  p.x_lower = Eigen::VectorXd::Constant(4, -inf);
  p.x_upper = Eigen::VectorXd::Constant(4, inf);
  p.g_lower = b;
  p.g_upper = b;
  p.x_initial = Eigen::VectorXd::Zero(4);
  for (int i = 0; i < 2; ++i)
    for (int j = 0; j < 4; ++j)
      if (A(i, j) != 0) {
        p.jacobian_rows.push_back(i);
        p.jacobian_cols.push_back(j);
      }
  for (int i = 0; i < 4; ++i)
    for (int j = 0; j <= i; ++j)
      if (Q(i, j) != 0) {
        p.hessian_rows.push_back(i);
        p.hessian_cols.push_back(j);
      }
  p.objective = [&](const ConstVectorRef& x) { return 0.5 * x.dot(Q * x) + c.dot(x); };
  p.gradient = [&](const ConstVectorRef& x, VectorRef g) { g = Q * x + c; };
  p.constraints = [&](const ConstVectorRef& x, VectorRef g) { g = A * x; };
  p.jacobian = [&](const ConstVectorRef&, VectorRef v) {
    for (size_t k = 0; k < p.jacobian_rows.size(); ++k)
      v[static_cast<Eigen::Index>(k)] = A(p.jacobian_rows[k], p.jacobian_cols[k]);
  };
  p.hessian = [&](const ConstVectorRef&, double s, const ConstVectorRef&, VectorRef v) {
    for (size_t k = 0; k < p.hessian_rows.size(); ++k)
      v[static_cast<Eigen::Index>(k)] = s * Q(p.hessian_rows[k], p.hessian_cols[k]);
  };

  Eigen::Matrix<double, 6, 6> K = Eigen::Matrix<double, 6, 6>::Zero();
  K.topLeftCorner<4, 4>() = Q;
  K.topRightCorner<4, 2>() = A.transpose();
  K.bottomLeftCorner<2, 4>() = A;
  Eigen::Matrix<double, 6, 1> rhs;
  rhs << -c, b;
  const Eigen::Matrix<double, 6, 1> kkt = K.partialPivLu().solve(rhs);

  NlpSolver solver;
  const NlpResult r = solver.Solve(p);
  ASSERT_EQ(r.status, NlpStatus::kSolved) << r.message;
  EXPECT_LT((r.x - kkt.head<4>()).norm(), 1e-7);
  EXPECT_LT((r.lambda - kkt.tail<2>()).norm(), 1e-7);
  EXPECT_NEAR(r.objective, p.objective(kkt.head<4>()), 1e-9);
}

TEST(NlpSolverTest, WarmStartedResolveTakesFewerIterations) {
  NlpSolver solver;  // one long-lived application for all three solves
  const NlpResult first = solver.Solve(Hs71(40.0));
  ASSERT_TRUE(first.success()) << first.message;
  // A neighbouring problem, as in receding-horizon control.
  const NlpProblem next = Hs71(40.2);
  const NlpResult cold = solver.Solve(next);
  const NlpResult warm = solver.Solve(next, &first);
  ASSERT_EQ(cold.status, NlpStatus::kSolved) << cold.message;
  ASSERT_EQ(warm.status, NlpStatus::kSolved) << warm.message;
  EXPECT_NEAR(warm.objective, cold.objective, 1e-7);
  EXPECT_LT((warm.x - cold.x).norm(), 1e-6);
  EXPECT_LT(warm.iterations, cold.iterations);
  std::printf("HS71 (sum x^2 = 40.2): cold %d iterations %.2f ms, warm %d iterations %.2f ms\n",
              cold.iterations, cold.solve_time_ms, warm.iterations, warm.solve_time_ms);
}

// The same problem object solved again re-optimizes (ReOptimizeTNLP); the answers must be
// those of a fresh solver, and a changed problem must be solved as the new problem.
TEST(NlpSolverTest, ReSolvingTheSameProblemMatchesAFreshSolver) {
  NlpSolver reused;
  NlpProblem p = Hs71(40.0);
  const NlpResult a = reused.Solve(p);
  p.g_lower[1] = p.g_upper[1] = 40.2;  // same structure, new values: re-optimized
  const NlpResult b = reused.Solve(p, &a);
  NlpSolver fresh;
  const NlpResult c = fresh.Solve(Hs71(40.2));
  ASSERT_TRUE(b.success()) << b.message;
  EXPECT_LT((b.x - c.x).norm(), 1e-6);
  EXPECT_NEAR(b.objective, c.objective, 1e-7);
  // A different problem object with another structure is set up from scratch.
  NlpProblem q;
  q.num_variables = 1;
  q.x_lower = Eigen::VectorXd::Constant(1, -10);
  q.x_upper = Eigen::VectorXd::Constant(1, 10);
  q.x_initial = Eigen::VectorXd::Zero(1);
  q.objective = [](const ConstVectorRef& x) { return (x[0] - 3.0) * (x[0] - 3.0); };
  q.gradient = [](const ConstVectorRef& x, VectorRef g) { g[0] = 2.0 * (x[0] - 3.0); };
  q.hessian_rows = {0};
  q.hessian_cols = {0};
  q.hessian = [](const ConstVectorRef&, double s, const ConstVectorRef&, VectorRef v) { v[0] = 2.0 * s; };
  const NlpResult d = reused.Solve(q);
  ASSERT_TRUE(d.success()) << d.message;
  EXPECT_NEAR(d.x[0], 3.0, 1e-6);
}

// The time limit is wall clock per solve, also when re-optimizing (Ipopt 3.11's max_cpu_time
// counts from the first solve): an impossible limit stops at the first iteration, every time.
TEST(NlpSolverTest, TimeLimitIsPerSolve) {
  NlpSolverOptions options;
  NlpSolver solver(options);
  NlpProblem p = Hs71(40.0);
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(solver.Solve(p).success());
  solver.set_max_time(1e-12);
  const NlpResult r = solver.Solve(p);
  EXPECT_EQ(r.status, NlpStatus::kMaxTime) << r.message;
  EXPECT_EQ(r.iterations, 0);
  solver.set_max_time(10.0);
  EXPECT_TRUE(solver.Solve(p).success());
  EXPECT_THROW(solver.set_max_time(0.0), std::invalid_argument);
}

std::string SolveError(NlpSolver* solver, const NlpProblem& p) {
  try {
    solver->Solve(p);
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "(no exception)";
}

TEST(NlpSolverTest, JacobianIndexOutOfRangeIsNamed) {
  NlpSolver solver;
  NlpProblem p = Hs71();
  p.jacobian_cols[5] = 4;  // only columns 0..3 exist
  const std::string msg = SolveError(&solver, p);
  EXPECT_NE(msg.find("jacobian structure entry 5"), std::string::npos) << msg;
  EXPECT_NE(msg.find("col 4"), std::string::npos) << msg;
  EXPECT_NE(msg.find("2 x 4"), std::string::npos) << msg;
}

TEST(NlpSolverTest, UpperTriangleHessianIsNamed) {
  NlpSolver solver;
  NlpProblem p = Hs71();
  std::swap(p.hessian_rows[1], p.hessian_cols[1]);  // (0, 1)
  const std::string msg = SolveError(&solver, p);
  EXPECT_NE(msg.find("hessian structure entry 1"), std::string::npos) << msg;
  EXPECT_NE(msg.find("upper triangle"), std::string::npos) << msg;
}

TEST(NlpSolverTest, NanObjectiveAtStartIsNamed) {
  NlpSolver solver;
  NlpProblem p = Hs71();
  p.objective = [](const ConstVectorRef& x) { return std::sqrt(-x[0]); };
  const std::string msg = SolveError(&solver, p);
  EXPECT_NE(msg.find("objective is NaN at the start point"), std::string::npos)
      << msg;
}

TEST(NlpSolverTest, WrongBoundSizeAndThrowingCallbackAreReported) {
  NlpSolver solver;
  NlpProblem p = Hs71();
  p.x_upper = Eigen::VectorXd::Constant(3, 5.0);
  const std::string msg = SolveError(&solver, p);
  EXPECT_NE(msg.find("x_upper has size 3 but num_variables is 4"), std::string::npos) << msg;

  // A callback that throws mid-solve becomes a status with its message, not a crash.
  NlpProblem q = Hs71();
  q.hessian = [](const ConstVectorRef&, double, const ConstVectorRef&, VectorRef) {
    throw std::runtime_error("model diverged");
  };
  const NlpResult r = solver.Solve(q);
  EXPECT_EQ(r.status, NlpStatus::kEvaluationError);
  EXPECT_NE(r.message.find("the hessian callback threw: model diverged"), std::string::npos)
      << r.message;
  // The same solver still solves a good problem afterwards.
  EXPECT_EQ(solver.Solve(Hs71()).status, NlpStatus::kSolved);
}

}  // namespace
}  // namespace spinner::optimization
