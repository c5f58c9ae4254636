#pragma once
/// @file
/// The pieces the shooting OCPs share (multiple_shooting.h, least_squares_shooting.h):
/// forward-mode automatic differentiation of a vector function of z = (x, u) with fixed-size
/// derivative vectors, and F(x, u), the RK4 discretization of a model's dynamics.
///
/// A function for EvalWithJacobian / EvalWeightedHessian is a generic callable
/// `f(const Vector<T, NZ>& z) -> Vector<T, NY>` that works for T = double and for
/// T = Eigen::AutoDiffScalar (write constants as plain doubles or T(c)).

#include <type_traits>

#include <Eigen/Core>
#include <unsupported/Eigen/AutoDiff>

namespace spinner::optimization {

template <class T, int N>
using Vector = Eigen::Matrix<T, N, 1>;

/// f(z) and its Jacobian df/dz [NY x NZ], one forward-mode pass.
template <int NZ, int NY, class F>
Vector<double, NY> EvalWithJacobian(const F& f, const Vector<double, NZ>& z,
                                    Eigen::Matrix<double, NY, NZ>* jacobian) {
  using AutoDiff = Eigen::AutoDiffScalar<Vector<double, NZ>>;
  Vector<AutoDiff, NZ> za;
  for (int i = 0; i < NZ; ++i) za[i] = AutoDiff(z[i], NZ, i);
  const Vector<AutoDiff, NY> ya = f(za);
  Vector<double, NY> y;
  for (int i = 0; i < NY; ++i) {
    y[i] = ya[i].value();
    jacobian->row(i) = ya[i].derivatives().transpose();
  }
  return y;
}

/// The Hessian of w^T f(z) [NZ x NZ] by forward-over-forward AutoDiff (entries with
/// w_i = 0 are skipped).
template <int NZ, int NY, class F>
Eigen::Matrix<double, NZ, NZ> EvalWeightedHessian(const F& f, const Vector<double, NZ>& z,
                                                  const Vector<double, NY>& w) {
  using Inner = Eigen::AutoDiffScalar<Vector<double, NZ>>;
  using Outer = Eigen::AutoDiffScalar<Vector<Inner, NZ>>;
  Vector<Outer, NZ> za;
  for (int i = 0; i < NZ; ++i) {
    Vector<Inner, NZ> d;
    for (int j = 0; j < NZ; ++j) d[j] = Inner(j == i ? 1.0 : 0.0, Vector<double, NZ>::Zero());
    za[i] = Outer(Inner(z[i], NZ, i), d);
  }
  const Vector<Outer, NY> ya = f(za);
  Eigen::Matrix<double, NZ, NZ> hess = Eigen::Matrix<double, NZ, NZ>::Zero();
  for (int i = 0; i < NY; ++i) {
    if (w[i] == 0.0) continue;
    for (int a = 0; a < NZ; ++a)
      hess.row(a) += w[i] * ya[i].derivatives()[a].derivatives().transpose();
  }
  return hess;
}

/// F(x, u) = `substeps` classical RK4 steps of model.Dynamics over dt with u held constant.
/// Model: `static constexpr int NX, NU;` and
/// `template <class T> Vector<T, NX> Dynamics(const Vector<T, NX>&, const Vector<T, NU>&) const`.
template <class Model>
class ShootingDiscretization {
 public:
  static constexpr int NX = Model::NX;
  static constexpr int NU = Model::NU;
  static constexpr int NZ = NX + NU;
  using StateVector = Vector<double, NX>;
  using InputVector = Vector<double, NU>;

  ShootingDiscretization(const Model& model, double dt, int substeps)
      : model_(model), dt_(dt), substeps_(substeps) {}

  const Model& model() const { return model_; }
  /// For model parameters that change between solves (e.g. a measured disturbance).
  Model& mutable_model() { return model_; }
  double dt() const { return dt_; }

  template <class T>
  Vector<T, NX> Discretize(const Vector<T, NX>& x, const Vector<T, NU>& u) const {
    const double h = dt_ / substeps_;
    const T half(0.5 * h), full(h), sixth(h / 6.0), two(2.0);
    Vector<T, NX> y = x;
    for (int s = 0; s < substeps_; ++s) {
      const Vector<T, NX> k1 = model_.template Dynamics<T>(y, u);
      const Vector<T, NX> k2 = model_.template Dynamics<T>(Vector<T, NX>(y + half * k1), u);
      const Vector<T, NX> k3 = model_.template Dynamics<T>(Vector<T, NX>(y + half * k2), u);
      const Vector<T, NX> k4 = model_.template Dynamics<T>(Vector<T, NX>(y + full * k3), u);
      y += sixth * (k1 + two * k2 + two * k3 + k4);
    }
    return y;
  }

  /// F(x, u) and [dF/dx dF/du].
  StateVector DiscretizeWithJacobian(const StateVector& x, const InputVector& u,
                                     Eigen::Matrix<double, NX, NZ>* jacobian) const {
    Vector<double, NZ> z;
    z << x, u;
    return EvalWithJacobian<NZ, NX>(AsFunctionOfZ(), z, jacobian);
  }

  /// Hessian of w^T F(x, u) with respect to (x, u).
  Eigen::Matrix<double, NZ, NZ> WeightedHessian(const StateVector& x, const InputVector& u,
                                                const StateVector& w) const {
    Vector<double, NZ> z;
    z << x, u;
    return EvalWeightedHessian<NZ, NX>(AsFunctionOfZ(), z, w);
  }

 private:
  auto AsFunctionOfZ() const {
    return [this](const auto& z) {
      using T = typename std::decay_t<decltype(z)>::Scalar;
      return Discretize<T>(Vector<T, NX>(z.template head<NX>()),
                           Vector<T, NU>(z.template tail<NU>()));
    };
  }

  Model model_;
  double dt_;
  int substeps_;
};

}  // namespace spinner::optimization
