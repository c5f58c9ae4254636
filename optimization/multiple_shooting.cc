#include "spinner/optimization/multiple_shooting.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

namespace spinner::optimization {

void MultipleShootingOptions::Validate() const {
  if (num_stages < 1)
    throw std::invalid_argument("MultipleShootingOptions: num_stages is " +
                                std::to_string(num_stages) + "; it must be >= 1");
  if (!(dt > 0.0) || !std::isfinite(dt))
    throw std::invalid_argument("MultipleShootingOptions: dt is " + std::to_string(dt) +
                                "; it must be finite and > 0");
  if (substeps < 1)
    throw std::invalid_argument("MultipleShootingOptions: substeps is " +
                                std::to_string(substeps) + "; it must be >= 1");
}

namespace internal {

void BuildShootingStructure(int nx, int nu, int num_stages, bool exact_hessian,
                            NlpProblem* p, bool dense_terminal) {
  const int nz = nx + nu;
  const int n = num_stages * nz + nx;
  const int m = (num_stages + 1) * nx;
  const double inf = std::numeric_limits<double>::infinity();
  p->num_variables = n;
  p->num_constraints = m;
  p->x_lower = Eigen::VectorXd::Constant(n, -inf);
  p->x_upper = Eigen::VectorXd::Constant(n, inf);
  p->x_initial = Eigen::VectorXd::Zero(n);
  p->g_lower = Eigen::VectorXd::Zero(m);
  p->g_upper = Eigen::VectorXd::Zero(m);
  p->jacobian_rows.clear();
  p->jacobian_cols.clear();
  const size_t nnz_j =
      static_cast<size_t>(nx) + static_cast<size_t>(num_stages) * static_cast<size_t>(nx * (nz + 1));
  p->jacobian_rows.reserve(nnz_j);
  p->jacobian_cols.reserve(nnz_j);
  for (int i = 0; i < nx; ++i) {  // x_0 = x_init
    p->jacobian_rows.push_back(i);
    p->jacobian_cols.push_back(i);
  }
  for (int k = 0; k < num_stages; ++k) {  // x_{k+1} - F(x_k, u_k)
    for (int i = 0; i < nx; ++i) {
      const int row = (k + 1) * nx + i;
      for (int j = 0; j < nz; ++j) {
        p->jacobian_rows.push_back(row);
        p->jacobian_cols.push_back(k * nz + j);
      }
      p->jacobian_rows.push_back(row);
      p->jacobian_cols.push_back((k + 1) * nz + i);
    }
  }
  p->hessian_rows.clear();
  p->hessian_cols.clear();
  if (exact_hessian) {
    for (int k = 0; k < num_stages; ++k)
      for (int a = 0; a < nz; ++a)
        for (int b = 0; b <= a; ++b) {
          p->hessian_rows.push_back(k * nz + a);
          p->hessian_cols.push_back(k * nz + b);
        }
    for (int a = 0; a < nx; ++a)
      for (int b = dense_terminal ? 0 : a; b <= a; ++b) {
        p->hessian_rows.push_back(num_stages * nz + a);
        p->hessian_cols.push_back(num_stages * nz + b);
      }
  } else {
    for (int j = 0; j < n; ++j) {
      p->hessian_rows.push_back(j);
      p->hessian_cols.push_back(j);
    }
  }
}

void ShiftShootingSolution(int nx, int nu, int num_stages, NlpResult* r, double stages) {
  if (!(stages > 0.0) || !std::isfinite(stages))
    throw std::invalid_argument("ShiftShootingSolution: stages is " + std::to_string(stages) +
                                "; it must be finite and > 0");
  const int nz = nx + nu;
  // Blocks b = 0..count-1 of `size` entries at offset + b * stride become the interpolation
  // at b + stages (clamped to the last block). Ascending b reads only blocks at or after b,
  // which are not yet overwritten.
  auto shift = [stages](Eigen::VectorXd& v, int offset, int count, int stride, int size) {
    for (int b = 0; b < count; ++b) {
      const double s = std::min(b + stages, static_cast<double>(count - 1));
      const int j = static_cast<int>(std::floor(s));
      const double a = s - j;
      const int j1 = std::min(j + 1, count - 1);
      v.segment(offset + b * stride, size) = (1.0 - a) * v.segment(offset + j * stride, size) +
                                             a * v.segment(offset + j1 * stride, size);
    }
  };
  auto shift_primal = [&](Eigen::VectorXd& v) {
    if (v.size() != num_stages * nz + nx) return;
    shift(v, 0, num_stages + 1, nz, nx);  // states x_0..x_N
    shift(v, nx, num_stages, nz, nu);     // inputs u_0..u_{N-1}
  };
  shift_primal(r->x);
  shift_primal(r->z_lower);
  shift_primal(r->z_upper);
  // Dynamics multipliers: block 0 is x_0's, blocks 1..N the N defects.
  if (r->lambda.size() == (num_stages + 1) * nx) shift(r->lambda, 0, num_stages + 1, nx, nx);
}

}  // namespace internal
}  // namespace spinner::optimization
