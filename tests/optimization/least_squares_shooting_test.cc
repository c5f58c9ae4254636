#include "spinner/optimization/least_squares_shooting.h"

#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <limits>
#include <random>
#include <vector>

#include <Eigen/Dense>

#include "spinner/optimization/multiple_shooting.h"
#include "spinner/systems/controllers/nmpc_model.h"
#include "tests/test_utilities/expect_message.h"
#include "tests/test_utilities/paper_vehicle_model.h"

namespace spinner::optimization {
namespace {

// x = [p, v], u = a; residual [x - x_ref; u - u_ref], p_k = [x_ref; u_ref].
struct LinearLsModel {
  static constexpr int NX = 2, NU = 1, NY = 3, NYN = 2, NP = 3;
  template <class T>
  Vector<T, NX> Dynamics(const Vector<T, NX>& x, const Vector<T, NU>& u) const {
    return Vector<T, NX>(x[1], u[0]);
  }
  template <class T>
  Vector<T, NY> StageResidual(const Vector<T, NX>& x, const Vector<T, NU>& u,
                              const Vector<double, NP>& p) const {
    return Vector<T, NY>(x[0] - p[0], x[1] - p[1], u[0] - p[2]);
  }
  template <class T>
  Vector<T, NYN> TerminalResidual(const Vector<T, NX>& x, const Vector<double, NP>& p) const {
    return Vector<T, NYN>(x[0] - p[0], x[1] - p[1]);
  }
};

// The same dynamics for MultipleShootingOcp.
struct DoubleIntegrator {
  static constexpr int NX = 2, NU = 1;
  template <class T>
  Vector<T, NX> Dynamics(const Vector<T, NX>& x, const Vector<T, NU>& u) const {
    return Vector<T, NX>(x[1], u[0]);
  }
};

// A damped pendulum (theta = 0 hanging) swung toward upright (theta = pi) with a residual
// that is nonlinear in the state: 2 sin((theta - pi) / 2) (zero upright, |.| = chord),
// the tip's height error 1 + cos(theta) ... and omega, u.
struct PendulumLsModel {
  static constexpr int NX = 2, NU = 1, NY = 4, NYN = 3, NP = 1;
  double g_over_l = 9.81, damping = 0.3;
  template <class T>
  Vector<T, NX> Dynamics(const Vector<T, NX>& x, const Vector<T, NU>& u) const {
    using std::sin;
    return Vector<T, NX>(x[1], -g_over_l * sin(x[0]) - damping * x[1] + u[0]);
  }
  template <class T>
  Vector<T, NYN> TerminalResidual(const Vector<T, NX>& x, const Vector<double, NP>& p) const {
    using std::cos;
    using std::sin;
    return Vector<T, NYN>(T(2.0) * sin(T(0.5) * (x[0] - p[0])), T(1.0) + cos(x[0]), x[1]);
  }
  template <class T>
  Vector<T, NY> StageResidual(const Vector<T, NX>& x, const Vector<T, NU>& u,
                              const Vector<double, NP>& p) const {
    const Vector<T, NYN> r = TerminalResidual<T>(x, p);
    return Vector<T, NY>(r[0], r[1], r[2], u[0]);
  }
};

constexpr int kN = 20;
constexpr double kDt = 0.05;

MultipleShootingOptions Options(int substeps = 1, int n = kN) {
  MultipleShootingOptions o;
  o.num_stages = n;
  o.dt = kDt;
  o.substeps = substeps;
  o.solver.tolerance = 1e-10;
  return o;
}

// The NLP's Hessian (lower triangle in the problem's structure) as a dense symmetric matrix.
Eigen::MatrixXd DenseHessian(const NlpProblem& problem, const Eigen::VectorXd& z, double s,
                             const Eigen::VectorXd& lambda) {
  Eigen::VectorXd v(problem.hessian_rows.size());
  problem.hessian(z, s, lambda, v);
  const int n = problem.num_variables;
  Eigen::MatrixXd h = Eigen::MatrixXd::Zero(n, n);
  for (size_t e = 0; e < problem.hessian_rows.size(); ++e) {
    const int r = problem.hessian_rows[e], c = problem.hessian_cols[e];
    h(r, c) += v[static_cast<Eigen::Index>(e)];
    if (r != c) h(c, r) += v[static_cast<Eigen::Index>(e)];
  }
  return h;
}

Eigen::MatrixXd DenseJacobian(const NlpProblem& problem, const Eigen::VectorXd& z) {
  Eigen::VectorXd v(problem.jacobian_rows.size());
  problem.jacobian(z, v);
  Eigen::MatrixXd j = Eigen::MatrixXd::Zero(problem.num_constraints, problem.num_variables);
  for (size_t e = 0; e < problem.jacobian_rows.size(); ++e)
    j(problem.jacobian_rows[e], problem.jacobian_cols[e]) += v[static_cast<Eigen::Index>(e)];
  return j;
}

Eigen::VectorXd Gradient(const NlpProblem& problem, const Eigen::VectorXd& z) {
  Eigen::VectorXd g(problem.num_variables);
  problem.gradient(z, g);
  return g;
}

// ---------------------------------------------------------------------------------------
// (a) The linear-quadratic case against MultipleShootingOcp and the discrete Riccati LQR.

TEST(LeastSquaresShootingTest, LinearModelMatchesMultipleShootingAndRiccatiLqr) {
  const Eigen::Vector2d q(10.0, 1.0), p(50.0, 5.0);
  const Eigen::Matrix<double, 1, 1> r = Eigen::Matrix<double, 1, 1>::Constant(0.1);
  LeastSquaresShootingOcp<LinearLsModel> ls({}, Options(3));
  MultipleShootingOcp<DoubleIntegrator> ms({}, Options(3));
  ls.SetWeights(Eigen::Vector3d(q[0], q[1], r(0)), p);
  ms.SetWeights(q, r, p);
  const Eigen::Vector2d x0(1.0, -0.5);
  ls.SetInitialState(x0);
  ms.SetInitialState(x0);
  const auto rl = ls.Solve();
  const auto rm = ms.Solve();
  ASSERT_TRUE(rl.nlp.success()) << rl.nlp.message;
  ASSERT_TRUE(rm.nlp.success()) << rm.nlp.message;
  ASSERT_EQ(rl.nlp.x.size(), rm.nlp.x.size());
  EXPECT_LT((rl.nlp.x - rm.nlp.x).cwiseAbs().maxCoeff(), 1e-6);
  EXPECT_NEAR(rl.nlp.objective, rm.nlp.objective, 1e-8 * (1.0 + std::abs(rm.nlp.objective)));

  // Exact zero-order-hold discretization (RK4 is exact for the double integrator).
  Eigen::Matrix2d A;
  A << 1.0, kDt, 0.0, 1.0;
  const Eigen::Vector2d B(0.5 * kDt * kDt, kDt);
  const Eigen::Matrix2d Q = q.asDiagonal();
  Eigen::Matrix2d S = p.asDiagonal();
  std::vector<Eigen::RowVector2d> K(kN);
  for (int k = kN - 1; k >= 0; --k) {
    const double denom = r(0) + B.dot(S * B);
    K[static_cast<size_t>(k)] = (B.transpose() * S * A) / denom;
    S = Q + A.transpose() * S * (A - B * K[static_cast<size_t>(k)]);
  }
  Eigen::Vector2d x = x0;
  for (int k = 0; k < kN; ++k) {
    const double u = -K[static_cast<size_t>(k)].dot(x);
    EXPECT_NEAR(rl.u[static_cast<size_t>(k)][0], u, 1e-6) << "stage " << k;
    EXPECT_LT((rl.x[static_cast<size_t>(k)] - x).cwiseAbs().maxCoeff(), 1e-6) << "stage " << k;
    x = A * x + B * u;
  }
  EXPECT_LT((rl.x[kN] - x).cwiseAbs().maxCoeff(), 1e-6);
  // The optimal cost is 1/2 x0^T S_0 x0.
  EXPECT_NEAR(rl.nlp.objective, 0.5 * x0.dot(S * x0), 1e-7 * (1.0 + rl.nlp.objective));
}

TEST(LeastSquaresShootingTest, LinearModelWithReferenceAndBoundsMatchesMultipleShooting) {
  LeastSquaresShootingOcp<LinearLsModel> ls({}, Options(2));
  MultipleShootingOcp<DoubleIntegrator> ms({}, Options(2));
  const Eigen::Vector2d q(10.0, 1.0), p(50.0, 5.0);
  const Eigen::Matrix<double, 1, 1> r = Eigen::Matrix<double, 1, 1>::Constant(0.05);
  ls.SetWeights(Eigen::Vector3d(q[0], q[1], r(0)), p);
  ms.SetWeights(q, r, p);
  for (int k = 0; k <= kN; ++k) {
    const double t = k * kDt;
    const Eigen::Vector2d xref(std::sin(3.0 * t), 3.0 * std::cos(3.0 * t));
    const double uref = -9.0 * std::sin(3.0 * t);
    ls.SetParameters(k, Eigen::Vector3d(xref[0], xref[1], uref));
    ms.SetReference(k, xref, Eigen::Matrix<double, 1, 1>::Constant(uref));
  }
  const Eigen::Matrix<double, 1, 1> lo = Eigen::Matrix<double, 1, 1>::Constant(-4.0),
                                    hi = Eigen::Matrix<double, 1, 1>::Constant(4.0);
  ls.SetInputBounds(lo, hi);
  ms.SetInputBounds(lo, hi);
  const Eigen::Vector2d x0(-0.5, 0.0);
  ls.SetInitialState(x0);
  ms.SetInitialState(x0);
  const auto rl = ls.Solve();
  const auto rm = ms.Solve();
  ASSERT_TRUE(rl.nlp.success()) << rl.nlp.message;
  ASSERT_TRUE(rm.nlp.success()) << rm.nlp.message;
  EXPECT_LT((rl.nlp.x - rm.nlp.x).cwiseAbs().maxCoeff(), 1e-6);
  int saturated = 0;
  for (const auto& u : rl.u) {
    EXPECT_GE(u[0], -4.0 - 1e-7);
    EXPECT_LE(u[0], 4.0 + 1e-7);
    saturated += std::abs(std::abs(u[0]) - 4.0) < 1e-5;
  }
  EXPECT_GT(saturated, 0);  // the bound is active, so the comparison covers it
}

// ---------------------------------------------------------------------------------------
// (b) Derivatives on the NMPC's model at a random point.

using systems::NmpcModel;
using NmpcOcp = LeastSquaresShootingOcp<NmpcModel>;

struct RandomNmpcPoint {
  Eigen::VectorXd z, lambda;
  Eigen::Matrix<double, NmpcModel::NY, 1> w;
  Eigen::Matrix<double, NmpcModel::NYN, 1> w_n;
  std::vector<Eigen::Matrix<double, NmpcModel::NP, 1>> params;  // [N + 1]
};

RandomNmpcPoint SetUpRandomNmpcProblem(NmpcOcp* ocp, std::mt19937* gen) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto unit_q = [&] {
    Eigen::Vector4d q(gauss(*gen), gauss(*gen), gauss(*gen), gauss(*gen));
    return Eigen::Vector4d(q.normalized());
  };
  Eigen::Matrix<double, NmpcModel::NY, 1> w;
  Eigen::Matrix<double, NmpcModel::NYN, 1> w_n;
  for (int i = 0; i < NmpcModel::NY; ++i) w[i] = 0.5 + 2.0 * (uni(*gen) + 1.0);
  for (int i = 0; i < NmpcModel::NYN; ++i) w_n[i] = 0.5 + 2.0 * (uni(*gen) + 1.0);
  ocp->SetWeights(w, w_n);
  RandomNmpcPoint out;
  out.w = w;
  out.w_n = w_n;
  for (int k = 0; k <= ocp->num_stages(); ++k) {
    Eigen::Matrix<double, NmpcModel::NP, 1> p;
    p << uni(*gen), uni(*gen), 1.0 + uni(*gen), unit_q(), uni(*gen), uni(*gen), uni(*gen),
        0.3 * uni(*gen), 0.3 * uni(*gen), 0.3 * uni(*gen), 3.0 + uni(*gen), 4.0 + uni(*gen),
        4.0 + uni(*gen);
    ocp->SetParameters(k, p);
    out.params.push_back(p);
  }
  const NlpProblem& problem = ocp->problem();
  out.z.resize(problem.num_variables);
  constexpr int nz = NmpcModel::NX + NmpcModel::NU;
  for (int k = 0; k <= ocp->num_stages(); ++k) {
    Eigen::Matrix<double, NmpcModel::NX, 1> x;
    x << uni(*gen), uni(*gen), 1.0 + uni(*gen), unit_q(), uni(*gen), uni(*gen), uni(*gen),
        uni(*gen), uni(*gen), 9.0 + uni(*gen);
    out.z.segment<NmpcModel::NX>(k * nz) = x;
    if (k < ocp->num_stages())
      out.z.segment<3>(k * nz + NmpcModel::NX) = Eigen::Vector3d(3.0 + uni(*gen), 4.0 + uni(*gen),
                                                                 4.0 + uni(*gen));
  }
  out.lambda.resize(problem.num_constraints);
  for (int i = 0; i < problem.num_constraints; ++i) out.lambda[i] = uni(*gen);
  return out;
}

// The NMPC's model of the paper's vehicle, damped to spin at 9.3 rad/s in hover.
NmpcModel TestModel() {
  const vehicle::VehicleModel v = ::spinner::testing::PaperVehicleModel();
  return NmpcModel(v, systems::CalcYawDampingForSpinRate(v, 9.3));
}

TEST(LeastSquaresShootingTest, NmpcGradientMatchesCentralDifferences) {
  std::mt19937 gen(11);
  NmpcOcp ocp(TestModel(), Options(1, 3));
  const RandomNmpcPoint pt = SetUpRandomNmpcProblem(&ocp, &gen);
  const NlpProblem& problem = ocp.problem();
  const Eigen::VectorXd g = Gradient(problem, pt.z);
  EXPECT_NEAR(ocp.Cost(pt.z), problem.objective(pt.z), 0.0);
  const double h = 1e-6;
  for (int j = 0; j < problem.num_variables; ++j) {
    Eigen::VectorXd zp = pt.z, zm = pt.z;
    zp[j] += h;
    zm[j] -= h;
    const double fd = (problem.objective(zp) - problem.objective(zm)) / (2 * h);
    EXPECT_NEAR(g[j], fd, 1e-6 * (1.0 + std::abs(fd))) << "variable " << j;
  }
}

TEST(LeastSquaresShootingTest, NmpcGaussNewtonHessianIsJtWJOfTheResidualDifferences) {
  std::mt19937 gen(12);
  NmpcOcp ocp(TestModel(), Options(1, 3));
  const RandomNmpcPoint pt = SetUpRandomNmpcProblem(&ocp, &gen);
  const NlpProblem& problem = ocp.problem();
  const double s = 0.7;
  const Eigen::MatrixXd hess = DenseHessian(problem, pt.z, s, pt.lambda);

  // J_r by central differences of the residuals, stage by stage.
  const auto& w = pt.w;
  const auto& w_n = pt.w_n;
  const auto& params = pt.params;
  // Sanity: these weights and parameters give the problem's cost.
  const NmpcModel& model = ocp.model();
  constexpr int NX = NmpcModel::NX, nz = NmpcModel::NX + NmpcModel::NU;
  auto stage_r = [&](int k, const Eigen::VectorXd& zk) {
    return model.StageResidual<double>(zk.head<NX>(), zk.tail<3>(), params[static_cast<size_t>(k)]);
  };
  auto terminal_r = [&](const Eigen::VectorXd& x) {
    return model.TerminalResidual<double>(x, params.back());
  };
  double cost = 0.0;
  for (int k = 0; k < ocp.num_stages(); ++k) {
    const Eigen::VectorXd r = stage_r(k, pt.z.segment<nz>(k * nz));
    cost += 0.5 * r.cwiseProduct(w).dot(r);
  }
  {
    const Eigen::VectorXd r = terminal_r(pt.z.tail<NX>());
    cost += 0.5 * r.cwiseProduct(w_n).dot(r);
  }
  ASSERT_NEAR(cost, problem.objective(pt.z), 1e-9 * (1.0 + cost));

  Eigen::MatrixXd expected = Eigen::MatrixXd::Zero(problem.num_variables, problem.num_variables);
  const double h = 1e-6;
  for (int k = 0; k < ocp.num_stages(); ++k) {
    const Eigen::VectorXd zk = pt.z.segment<nz>(k * nz);
    Eigen::MatrixXd jr(NmpcModel::NY, nz);
    for (int j = 0; j < nz; ++j) {
      Eigen::VectorXd zp = zk, zm = zk;
      zp[j] += h;
      zm[j] -= h;
      jr.col(j) = (stage_r(k, zp) - stage_r(k, zm)) / (2 * h);
    }
    expected.block<nz, nz>(k * nz, k * nz) = s * jr.transpose() * w.asDiagonal() * jr;
  }
  {
    const Eigen::VectorXd xn = pt.z.tail<NX>();
    Eigen::MatrixXd jr(NmpcModel::NYN, NX);
    for (int j = 0; j < NX; ++j) {
      Eigen::VectorXd xp = xn, xm = xn;
      xp[j] += h;
      xm[j] -= h;
      jr.col(j) = (terminal_r(xp) - terminal_r(xm)) / (2 * h);
    }
    const int o = ocp.num_stages() * nz;
    expected.block<NX, NX>(o, o) = s * jr.transpose() * w_n.asDiagonal() * jr;
  }
  const double scale = 1.0 + expected.cwiseAbs().maxCoeff();
  EXPECT_LT((hess - expected).cwiseAbs().maxCoeff(), 1e-6 * scale)
      << "max |H - s J^T W J| " << (hess - expected).cwiseAbs().maxCoeff();
  // Gauss-Newton ignores the multipliers.
  const Eigen::MatrixXd other = DenseHessian(problem, pt.z, s, Eigen::VectorXd(-3.0 * pt.lambda));
  EXPECT_EQ((hess - other).cwiseAbs().maxCoeff(), 0.0);
}

TEST(LeastSquaresShootingTest, NmpcExactHessianMatchesDifferencesOfTheLagrangianGradient) {
  std::mt19937 gen(13);
  MultipleShootingOptions o = Options(1, 3);
  o.hessian = HessianApproximation::kExact;
  NmpcOcp ocp(TestModel(), o);
  const RandomNmpcPoint pt = SetUpRandomNmpcProblem(&ocp, &gen);
  const NlpProblem& problem = ocp.problem();
  const double s = 0.7;
  const Eigen::MatrixXd hess = DenseHessian(problem, pt.z, s, pt.lambda);
  // grad_z (s f + lambda^T g) by the problem's own first derivatives (checked above and
  // by the Jacobian check below), differenced.
  auto lagrangian_gradient = [&](const Eigen::VectorXd& z) {
    return Eigen::VectorXd(s * Gradient(problem, z) +
                           DenseJacobian(problem, z).transpose() * pt.lambda);
  };
  const double h = 1e-6;
  double worst = 0.0, scale = 1.0;
  for (int j = 0; j < problem.num_variables; ++j) {
    Eigen::VectorXd zp = pt.z, zm = pt.z;
    zp[j] += h;
    zm[j] -= h;
    const Eigen::VectorXd fd = (lagrangian_gradient(zp) - lagrangian_gradient(zm)) / (2 * h);
    worst = std::max(worst, (hess.col(j) - fd).cwiseAbs().maxCoeff());
    scale = std::max(scale, fd.cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst, 1e-5 * scale) << "max |H - d(grad L)| " << worst << " (scale " << scale << ")";

  // And the constraint Jacobian against differences of the constraints.
  const Eigen::MatrixXd jac = DenseJacobian(problem, pt.z);
  double worst_j = 0.0;
  for (int j = 0; j < problem.num_variables; ++j) {
    Eigen::VectorXd zp = pt.z, zm = pt.z, gp(problem.num_constraints), gm(problem.num_constraints);
    zp[j] += h;
    zm[j] -= h;
    problem.constraints(zp, gp);
    problem.constraints(zm, gm);
    worst_j = std::max(worst_j, (jac.col(j) - (gp - gm) / (2 * h)).cwiseAbs().maxCoeff());
  }
  EXPECT_LT(worst_j, 1e-6);
}

// ---------------------------------------------------------------------------------------
// (c) Exact Hessian and Gauss-Newton reach the same optimum of a nonlinear problem.

TEST(LeastSquaresShootingTest, ExactHessianAndGaussNewtonReachTheSameOptimum) {
  MultipleShootingOptions exact_options = Options(2);
  exact_options.hessian = HessianApproximation::kExact;
  using Ocp = LeastSquaresShootingOcp<PendulumLsModel>;
  Ocp exact({}, exact_options), gauss_newton({}, Options(2));
  for (Ocp* ocp : {&exact, &gauss_newton}) {
    ocp->SetWeights(Eigen::Vector4d(20.0, 5.0, 0.5, 0.02), Eigen::Vector3d(200.0, 50.0, 5.0));
    for (int k = 0; k <= kN; ++k) ocp->SetParameters(k, Eigen::Matrix<double, 1, 1>::Constant(M_PI));
    ocp->SetInputBounds(Ocp::InputVector::Constant(-15.0), Ocp::InputVector::Constant(15.0));
    ocp->SetInitialState(Ocp::StateVector(M_PI - 0.8, 0.0));
    ocp->SetInputGuess(Ocp::InputVector::Constant(9.81 * std::sin(0.8)));
  }
  const auto re = exact.Solve();
  const auto rg = gauss_newton.Solve();
  ASSERT_TRUE(re.nlp.success()) << re.nlp.message;
  ASSERT_TRUE(rg.nlp.success()) << rg.nlp.message;
  EXPECT_LT((re.nlp.x - rg.nlp.x).cwiseAbs().maxCoeff(), 1e-5);
  EXPECT_NEAR(re.nlp.objective, rg.nlp.objective, 1e-8 * (1.0 + re.nlp.objective));
  // A nonlinear problem indeed: the residual curvature is not negligible at the optimum.
  EXPECT_GT(re.nlp.objective, 1e-3);
  EXPECT_NEAR(re.x.back()[0], M_PI, 0.2);  // it got near upright
  std::cout << "[ pendulum least squares N=20 ] exact " << re.nlp.iterations << " it, GN "
            << rg.nlp.iterations << " it, cost " << re.nlp.objective << "\n";
}

// ---------------------------------------------------------------------------------------
// (d) Shifts.

NlpResult RandomSolution(int nx, int nu, int n, std::mt19937* gen) {
  std::uniform_real_distribution<double> uni(-1.0, 1.0);
  auto random = [&](int size) {
    Eigen::VectorXd v(size);
    for (int i = 0; i < size; ++i) v[i] = uni(*gen);
    return v;
  };
  NlpResult r;
  r.x = random(n * (nx + nu) + nx);
  r.z_lower = random(n * (nx + nu) + nx);
  r.z_upper = random(n * (nx + nu) + nx);
  r.lambda = random((n + 1) * nx);
  return r;
}

TEST(LeastSquaresShootingTest, ShiftByOneIsTheClassicShiftAndFractionsInterpolate) {
  constexpr int nx = 3, nu = 2, n = 6, nz = nx + nu;
  std::mt19937 gen(21);
  const NlpResult old = RandomSolution(nx, nu, n, &gen);
  auto state = [&](const Eigen::VectorXd& v, int k) { return Eigen::VectorXd(v.segment(k * nz, nx)); };
  auto input = [&](const Eigen::VectorXd& v, int k) {
    return Eigen::VectorXd(v.segment(k * nz + nx, nu));
  };
  auto mult = [&](const Eigen::VectorXd& v, int k) { return Eigen::VectorXd(v.segment(k * nx, nx)); };

  NlpResult one = old;
  internal::ShiftShootingSolution(nx, nu, n, &one, 1.0);
  for (const auto member : {&NlpResult::x, &NlpResult::z_lower, &NlpResult::z_upper}) {
    const Eigen::VectorXd& a = old.*member;
    const Eigen::VectorXd& b = one.*member;
    for (int k = 0; k < n; ++k) EXPECT_EQ(state(b, k), state(a, k + 1)) << "state " << k;
    EXPECT_EQ(state(b, n), state(a, n));
    for (int k = 0; k + 1 < n; ++k) EXPECT_EQ(input(b, k), input(a, k + 1)) << "input " << k;
    EXPECT_EQ(input(b, n - 1), input(a, n - 1));
  }
  for (int k = 0; k < n; ++k) EXPECT_EQ(mult(one.lambda, k), mult(old.lambda, k + 1));
  EXPECT_EQ(mult(one.lambda, n), mult(old.lambda, n));

  // 0.2 stage: block b <- 0.8 old_b + 0.2 old_{b+1}; the last block is held.
  NlpResult frac = old;
  internal::ShiftShootingSolution(nx, nu, n, &frac, 0.2);
  for (int k = 0; k < n; ++k)
    EXPECT_LT((state(frac.x, k) - (0.8 * state(old.x, k) + 0.2 * state(old.x, k + 1)))
                  .cwiseAbs().maxCoeff(), 1e-15) << "state " << k;
  EXPECT_EQ(state(frac.x, n), state(old.x, n));
  for (int k = 0; k + 1 < n; ++k)
    EXPECT_LT((input(frac.x, k) - (0.8 * input(old.x, k) + 0.2 * input(old.x, k + 1)))
                  .cwiseAbs().maxCoeff(), 1e-15) << "input " << k;
  EXPECT_EQ(input(frac.x, n - 1), input(old.x, n - 1));
  for (int k = 0; k < n; ++k)
    EXPECT_LT((mult(frac.lambda, k) - (0.8 * mult(old.lambda, k) + 0.2 * mult(old.lambda, k + 1)))
                  .cwiseAbs().maxCoeff(), 1e-15) << "multiplier block " << k;
  EXPECT_LT((state(frac.z_upper, 2) - (0.8 * state(old.z_upper, 2) + 0.2 * state(old.z_upper, 3)))
                .cwiseAbs().maxCoeff(), 1e-15);

  // 2.5 stages: halfway between k+2 and k+3, clamped at the end.
  NlpResult far = old;
  internal::ShiftShootingSolution(nx, nu, n, &far, 2.5);
  EXPECT_LT((state(far.x, 0) - 0.5 * (state(old.x, 2) + state(old.x, 3))).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_LT((state(far.x, n - 3) - 0.5 * (state(old.x, n - 1) + state(old.x, n))).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_EQ(state(far.x, n - 2), state(old.x, n));
  EXPECT_EQ(input(far.x, n - 3), input(old.x, n - 1));

  // Five 0.2-stage shifts of a trajectory linear in k equal one 1-stage shift, away from the
  // end (the held last block bends the ramp there, and each shift carries the bend one block
  // back, so the first m - 5 blocks are exact).
  {
    constexpr int m = 12;
    NlpResult ramp = RandomSolution(nx, nu, m, &gen);
    for (int k = 0; k <= m; ++k) ramp.x.segment(k * nz, nx).setConstant(0.5 * k);
    for (int k = 0; k < m; ++k) ramp.x.segment(k * nz + nx, nu).setConstant(-1.0 * k);
    NlpResult five = ramp, single = ramp;
    for (int i = 0; i < 5; ++i) internal::ShiftShootingSolution(nx, nu, m, &five, 0.2);
    internal::ShiftShootingSolution(nx, nu, m, &single, 1.0);
    for (int k = 0; k + 5 < m; ++k) {
      EXPECT_LT((state(five.x, k) - state(single.x, k)).cwiseAbs().maxCoeff(), 1e-14) << k;
      EXPECT_LT((input(five.x, k) - input(single.x, k)).cwiseAbs().maxCoeff(), 1e-14) << k;
    }
  }

  // The OCP's Shift is this function.
  LeastSquaresShootingOcp<LinearLsModel> ocp({}, Options(1, n));
  const NlpResult sol = RandomSolution(2, 1, n, &gen);
  NlpResult a = sol, b = sol;
  ocp.Shift(&a, 0.2);
  internal::ShiftShootingSolution(2, 1, n, &b, 0.2);
  EXPECT_EQ(a.x, b.x);
  EXPECT_EQ(a.lambda, b.lambda);
}

// ---------------------------------------------------------------------------------------
// (e) Bad inputs.

TEST(LeastSquaresShootingTest, BadInputsThrowNamingTheArgument) {
  LeastSquaresShootingOcp<LinearLsModel> ocp({}, Options(1, 5));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_MESSAGE(ocp.SetParameters(2, Eigen::Vector3d(0.0, nan, 0.0)), "SetParameters", "stage 2",
                 "not finite");
  EXPECT_MESSAGE(ocp.SetParameters(6, Eigen::Vector3d::Zero()), "SetParameters", "stage 6",
                 "[0, 5]");
  EXPECT_MESSAGE(ocp.SetParameters(-1, Eigen::Vector3d::Zero()), "SetParameters", "stage -1");
  EXPECT_THROW(ocp.SetParameters(6, Eigen::Vector3d::Zero()), std::out_of_range);
  EXPECT_THROW(ocp.SetParameters(0, Eigen::Vector3d::Constant(nan)), std::invalid_argument);
  EXPECT_MESSAGE(ocp.SetWeights(Eigen::Vector3d(1.0, -1.0, 1.0), Eigen::Vector2d::Ones()),
                 "SetWeights", "weights");
  EXPECT_MESSAGE(ocp.SetWeights(Eigen::Vector3d::Ones(), Eigen::Vector2d(1.0, -0.1)),
                 "SetWeights", "weights");
  EXPECT_MESSAGE(ocp.SetWeights(Eigen::Vector3d(nan, 1.0, 1.0), Eigen::Vector2d::Ones()),
                 "SetWeights");
  EXPECT_MESSAGE(ocp.SetInitialState(Eigen::Vector2d(nan, 0.0)), "SetInitialState", "x_init");
  EXPECT_MESSAGE(ocp.SetInputBounds(Eigen::Matrix<double, 1, 1>::Constant(1.0),
                                    Eigen::Matrix<double, 1, 1>::Constant(-1.0)),
                 "SetInputBounds");
  EXPECT_MESSAGE(ocp.SetInputBounds(Eigen::Matrix<double, 1, 1>::Constant(nan),
                                    Eigen::Matrix<double, 1, 1>::Constant(1.0)),
                 "SetInputBounds", "NaN");
  std::mt19937 gen(3);
  NlpResult sol = RandomSolution(2, 1, 5, &gen);
  EXPECT_MESSAGE(ocp.Shift(&sol, -1.0), "stages");
  EXPECT_MESSAGE(ocp.Shift(&sol, nan), "stages");
  EXPECT_MESSAGE(ocp.Shift(&sol, 0.0), "stages");
  // Options are validated by the constructor, naming the field.
  MultipleShootingOptions o = Options(1, 5);
  o.dt = -0.1;
  EXPECT_MESSAGE(LeastSquaresShootingOcp<LinearLsModel>({}, o), "dt");
  o = Options(0, 5);
  EXPECT_MESSAGE(LeastSquaresShootingOcp<LinearLsModel>({}, o), "substeps");
  o = Options(1, 0);
  EXPECT_MESSAGE(LeastSquaresShootingOcp<LinearLsModel>({}, o), "num_stages");
  // Nothing was changed by the rejected calls: the problem still solves from the defaults.
  ocp.SetInitialState(Eigen::Vector2d(1.0, 0.0));
  const auto res = ocp.Solve();
  EXPECT_TRUE(res.nlp.success()) << res.nlp.message;
}

}  // namespace
}  // namespace spinner::optimization
