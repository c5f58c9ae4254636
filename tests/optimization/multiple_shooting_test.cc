#include "spinner/optimization/multiple_shooting.h"

#include <cmath>
#include <iostream>
#include <vector>

#include <Eigen/Dense>
#include <gtest/gtest.h>

namespace spinner::optimization {
namespace {

// x = [p, v], u = a.
struct DoubleIntegrator {
  static constexpr int NX = 2, NU = 1;
  template <class T>
  Vector<T, NX> Dynamics(const Vector<T, NX>& x, const Vector<T, NU>& u) const {
    return Vector<T, NX>(x[1], u[0]);
  }
};

// x = [theta, omega], u = torque; nonlinear in x and u.
struct Pendulum {
  static constexpr int NX = 2, NU = 1;
  double g_over_l = 9.81, damping = 0.3;
  template <class T>
  Vector<T, NX> Dynamics(const Vector<T, NX>& x, const Vector<T, NU>& u) const {
    using std::cos;
    using std::sin;
    return Vector<T, NX>(x[1], -g_over_l * sin(x[0]) - damping * x[1] + u[0] * cos(x[0]) +
                                   T(0.1) * u[0] * u[0] * x[1]);
  }
};

constexpr int kN = 20;
constexpr double kDt = 0.05;

MultipleShootingOptions Options(int substeps = 1) {
  MultipleShootingOptions o;
  o.num_stages = kN;
  o.dt = kDt;
  o.substeps = substeps;
  return o;
}

TEST(MultipleShootingTest, DoubleIntegratorMatchesRiccatiLqr) {
  MultipleShootingOcp<DoubleIntegrator> ocp({}, Options(3));
  const Eigen::Vector2d q(10.0, 1.0), p(50.0, 5.0);
  const Eigen::Matrix<double, 1, 1> r = Eigen::Matrix<double, 1, 1>::Constant(0.1);
  ocp.SetWeights(q, r, p);
  const Eigen::Vector2d x0(1.0, -0.5);
  ocp.SetInitialState(x0);
  const auto res = ocp.Solve();
  ASSERT_TRUE(res.nlp.success()) << res.nlp.message;

  // Exact discretization with zero-order-hold input.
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
    EXPECT_NEAR(res.u[static_cast<size_t>(k)][0], u, 1e-6) << "stage " << k;
    EXPECT_LT((res.x[static_cast<size_t>(k)] - x).cwiseAbs().maxCoeff(), 1e-6) << "stage " << k;
    x = A * x + B * u;
  }
  EXPECT_LT((res.x[kN] - x).cwiseAbs().maxCoeff(), 1e-6);
  std::cout << "[ double integrator N=20 unbounded ] " << res.nlp.iterations << " iterations, "
            << res.nlp.solve_time_ms << " ms\n";
}

TEST(MultipleShootingTest, TightInputBoundIsRespectedAndSaturatedAtStart) {
  MultipleShootingOcp<DoubleIntegrator> ocp({}, Options());
  ocp.SetWeights(Eigen::Vector2d(10.0, 1.0), Eigen::Matrix<double, 1, 1>::Constant(0.01),
                 Eigen::Vector2d(50.0, 5.0));
  const double umax = 0.5;
  ocp.SetInputBounds(Eigen::Matrix<double, 1, 1>::Constant(-umax),
                     Eigen::Matrix<double, 1, 1>::Constant(umax));
  ocp.SetInitialState(Eigen::Vector2d(2.0, 0.0));
  const auto res = ocp.Solve();
  ASSERT_TRUE(res.nlp.success()) << res.nlp.message;
  for (const auto& u : res.u) {
    EXPECT_GE(u[0], -umax - 1e-7);
    EXPECT_LE(u[0], umax + 1e-7);
  }
  EXPECT_NEAR(res.u[0][0], -umax, 1e-6);
  EXPECT_NEAR(res.u[1][0], -umax, 1e-6);
}

TEST(MultipleShootingTest, AutoDiffJacobianMatchesCentralDifferences) {
  MultipleShootingOcp<Pendulum> ocp({}, Options(4));
  using Ocp = MultipleShootingOcp<Pendulum>;
  for (const Eigen::Vector3d& z : {Eigen::Vector3d(0.3, -1.2, 0.7), Eigen::Vector3d(2.5, 3.0, -2.0)}) {
    const Ocp::StateVector x = z.head<2>();
    const Ocp::InputVector u = z.tail<1>();
    Eigen::Matrix<double, 2, 3> jac;
    const Ocp::StateVector f = ocp.DiscretizeWithJacobian(x, u, &jac);
    EXPECT_LT((f - ocp.Discretize<double>(x, u)).norm(), 1e-14);
    const double h = 1e-5;
    for (int j = 0; j < 3; ++j) {
      Eigen::Vector3d zp = z, zm = z;
      zp[j] += h;
      zm[j] -= h;
      const Ocp::StateVector fp = ocp.Discretize<double>(Ocp::StateVector(zp.head<2>()),
                                                         Ocp::InputVector(zp.tail<1>()));
      const Ocp::StateVector fm = ocp.Discretize<double>(Ocp::StateVector(zm.head<2>()),
                                                         Ocp::InputVector(zm.tail<1>()));
      const Eigen::Vector2d fd = (fp - fm) / (2 * h);
      EXPECT_LT((jac.col(j) - fd).cwiseAbs().maxCoeff(), 1e-6) << "column " << j;
    }
  }
  // And the whole NLP solves (swing toward theta = 0 with bounded torque).
  ocp.SetInputBounds(Ocp::InputVector::Constant(-3.0), Ocp::InputVector::Constant(3.0));
  ocp.SetInitialState(Ocp::StateVector(1.0, 0.0));
  const auto res = ocp.Solve();
  EXPECT_TRUE(res.nlp.success()) << res.nlp.message;
}

TEST(MultipleShootingTest, ExactHessianMatchesDifferencesAndGaussNewtonSolution) {
  using Ocp = MultipleShootingOcp<Pendulum>;
  MultipleShootingOptions exact_options = Options(2);
  exact_options.hessian = HessianApproximation::kExact;
  Ocp exact({}, exact_options), gauss_newton({}, Options(2));
  const Ocp::StateVector x(0.8, -0.4), w(1.3, -0.7);
  const Ocp::InputVector u = Ocp::InputVector::Constant(0.6);
  const Eigen::Matrix3d hess = exact.DiscretizeWeightedHessian(x, u, w);
  EXPECT_LT((hess - hess.transpose()).cwiseAbs().maxCoeff(), 1e-12);
  const double h = 1e-5;
  for (int j = 0; j < 3; ++j) {
    Eigen::Vector3d zp, zm;
    zp << x, u;
    zm = zp;
    zp[j] += h;
    zm[j] -= h;
    Eigen::Matrix<double, 2, 3> jp, jm;
    exact.DiscretizeWithJacobian(zp.head<2>(), zp.tail<1>(), &jp);
    exact.DiscretizeWithJacobian(zm.head<2>(), zm.tail<1>(), &jm);
    const Eigen::Vector3d fd = ((jp - jm).transpose() * w) / (2 * h);
    EXPECT_LT((hess.col(j) - fd).cwiseAbs().maxCoeff(), 1e-6) << "column " << j;
  }
  for (Ocp* ocp : {&exact, &gauss_newton}) {
    ocp->SetInputBounds(Ocp::InputVector::Constant(-3.0), Ocp::InputVector::Constant(3.0));
    ocp->SetInitialState(Ocp::StateVector(1.0, 0.0));
  }
  const auto re = exact.Solve();
  const auto rg = gauss_newton.Solve();
  ASSERT_TRUE(re.nlp.success()) << re.nlp.message;
  ASSERT_TRUE(rg.nlp.success()) << rg.nlp.message;
  EXPECT_LT((re.nlp.x - rg.nlp.x).cwiseAbs().maxCoeff(), 1e-5);
  std::cout << "[ pendulum N=20 bounded ] exact Hessian " << re.nlp.iterations << " it "
            << re.nlp.solve_time_ms << " ms, Gauss-Newton " << rg.nlp.iterations << " it "
            << rg.nlp.solve_time_ms << " ms\n";
}

TEST(MultipleShootingTest, ShiftedWarmStartTakesFewerIterationsThanCold) {
  auto setup = [](MultipleShootingOcp<DoubleIntegrator>& ocp) {
    ocp.SetWeights(Eigen::Vector2d(10.0, 1.0), Eigen::Matrix<double, 1, 1>::Constant(0.01),
                   Eigen::Vector2d(50.0, 5.0));
    ocp.SetInputBounds(Eigen::Matrix<double, 1, 1>::Constant(-1.0),
                       Eigen::Matrix<double, 1, 1>::Constant(1.0));
  };
  MultipleShootingOcp<DoubleIntegrator> warm({}, Options()), cold({}, Options());
  setup(warm);
  setup(cold);
  EXPECT_FALSE(warm.ShiftWarmStart());  // nothing to shift yet
  Eigen::Vector2d x(2.0, 0.0);
  warm.SetInitialState(x);
  auto first = warm.Solve();
  ASSERT_TRUE(first.nlp.success());
  std::cout << "[ double integrator N=20 bounded, first solve (cold) ] " << first.nlp.iterations
            << " iterations, " << first.nlp.solve_time_ms << " ms\n";
  int warm_total = 0, cold_total = 0;
  for (int step = 0; step < 3; ++step) {
    x = first.x[1];  // the plant follows the plan
    warm.SetInitialState(x);
    ASSERT_TRUE(warm.ShiftWarmStart());
    const auto w = warm.Solve();
    cold.SetInitialState(x);
    const auto c = cold.Solve();
    ASSERT_TRUE(w.nlp.success()) << w.nlp.message;
    ASSERT_TRUE(c.nlp.success()) << c.nlp.message;
    EXPECT_LE(w.nlp.iterations, c.nlp.iterations) << "step " << step;
    warm_total += w.nlp.iterations;
    cold_total += c.nlp.iterations;
    EXPECT_NEAR(w.nlp.objective, c.nlp.objective, 1e-5 * (1.0 + std::abs(c.nlp.objective)));
    EXPECT_LT((w.nlp.x - c.nlp.x).cwiseAbs().maxCoeff(), 1e-4);
    std::cout << "[ double integrator N=20 bounded, step " << step << " ] cold "
              << c.nlp.iterations << " it " << c.nlp.solve_time_ms << " ms, warm "
              << w.nlp.iterations << " it " << w.nlp.solve_time_ms << " ms\n";
    first = w;
  }
  EXPECT_LT(warm_total, cold_total);
}

}  // namespace
}  // namespace spinner::optimization
