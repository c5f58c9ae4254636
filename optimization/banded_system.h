#pragma once
/// @file
/// BandedSystem: a square n x n matrix with kLower sub-diagonals and kUpper super-diagonals,
/// factorized in place by Gaussian elimination without pivoting (LU = A, unit lower L) and
/// solved for several right-hand sides. The MINCO solver (minco.h) is its user.
///
/// Storage is row-major over the band: entry (i, j), i - kLower <= j <= i + kUpper, lives at
/// band_[i * kWidth + (j - i + kLower)], kWidth = kLower + kUpper + 1, so row k of U (the pivot
/// row of step k) is contiguous. Without pivoting there is no fill outside the band: L has the
/// kLower sub-diagonals of A, U its kUpper super-diagonals.
///
/// @code
///   for k = 0..n-1:                                 // O(n kLower kUpper)
///     for i = k+1..min(k+kLower, n-1):
///       l = a(i,k) / a(k,k);  a(i,k) = l            // skipped when a(i,k) == 0
///       for j = k+1..min(k+kUpper, n-1):  a(i,j) -= l a(k,j)
///   solve L y = b (forward), U x = y (backward)     // O(n (kLower + kUpper)) per column
/// @endcode
/// Elimination without pivoting exists exactly when every leading principal minor of A is
/// nonsingular. That is a property of the caller's matrix (minco.h proves it for its
/// ordering); Factorize checks each pivot and reports a zero or non-finite one.
///
/// Allocation: Resize allocates; Reset, operator(), Factorize and Solve do not.

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

namespace spinner::optimization {

template <int kLower, int kUpper>
class BandedSystem {
 public:
  static constexpr int kWidth = kLower + kUpper + 1;

  BandedSystem() = default;
  explicit BandedSystem(int n) { Resize(n); }

  /// Sets the dimension to n (>= 1) and zeros the matrix. Allocates.
  void Resize(int n) {
    if (n < 1)
      throw std::invalid_argument("BandedSystem::Resize: n is " + std::to_string(n) +
                                  "; it must be >= 1");
    n_ = n;
    band_.assign(static_cast<std::size_t>(n) * kWidth, 0.0);
  }
  int size() const { return n_; }

  /// Zeros every entry of the band (keeps the dimension). No allocation.
  void Reset() { std::fill(band_.begin(), band_.end(), 0.0); }

  /// Entry (i, j); requires i - kLower <= j <= i + kUpper (checked in debug builds only).
  double& operator()(int i, int j) { return band_[Index(i, j)]; }
  double operator()(int i, int j) const { return band_[Index(i, j)]; }

  /// In-place LU without pivoting. Throws std::runtime_error naming the step if a pivot is
  /// zero or not finite (the matrix then has a singular leading minor, or holds a NaN).
  void Factorize() {
    double* a = band_.data();
    for (int k = 0; k < n_; ++k) {
      double* row_k = a + static_cast<std::ptrdiff_t>(k) * kWidth + kLower;  // &a(k, k)
      const double pivot = row_k[0];
      if (pivot == 0.0 || !std::isfinite(pivot))
        throw std::runtime_error("BandedSystem::Factorize: pivot " + std::to_string(k) + " is " +
                                 std::to_string(pivot) + " (singular leading minor)");
      const double inv_pivot = 1.0 / pivot;
      const int i_end = std::min(k + kLower, n_ - 1);
      const int j_count = std::min(kUpper, n_ - 1 - k);
      for (int i = k + 1; i <= i_end; ++i) {
        double* row_i = a + static_cast<std::ptrdiff_t>(i) * kWidth + kLower + (k - i);  // &a(i,k)
        if (row_i[0] == 0.0) continue;
        const double l = row_i[0] * inv_pivot;
        row_i[0] = l;
        for (int j = 1; j <= j_count; ++j) row_i[j] -= l * row_k[j];
      }
    }
  }

  /// Solves A X = B in place after Factorize. B is n x m, row-major with row stride m
  /// (b[i * m + c] is row i, column c). No allocation.
  template <int m>
  void Solve(double* b) const {
    const double* a = band_.data();
    for (int i = 1; i < n_; ++i) {  // forward: L y = b, L unit lower
      const int j_begin = std::max(0, i - kLower);
      const double* row_i = a + static_cast<std::ptrdiff_t>(i) * kWidth + kLower;
      double acc[m];
      for (int c = 0; c < m; ++c) acc[c] = b[i * m + c];
      for (int j = j_begin; j < i; ++j) {
        const double l = row_i[j - i];
        if (l == 0.0) continue;
        for (int c = 0; c < m; ++c) acc[c] -= l * b[j * m + c];
      }
      for (int c = 0; c < m; ++c) b[i * m + c] = acc[c];
    }
    for (int i = n_ - 1; i >= 0; --i) {  // backward: U x = y
      const int j_end = std::min(n_ - 1, i + kUpper);
      const double* row_i = a + static_cast<std::ptrdiff_t>(i) * kWidth + kLower;
      double acc[m];
      for (int c = 0; c < m; ++c) acc[c] = b[i * m + c];
      for (int j = i + 1; j <= j_end; ++j) {
        const double u = row_i[j - i];
        if (u == 0.0) continue;
        for (int c = 0; c < m; ++c) acc[c] -= u * b[j * m + c];
      }
      const double inv = 1.0 / row_i[0];
      for (int c = 0; c < m; ++c) b[i * m + c] = acc[c] * inv;
    }
  }

 private:
  std::size_t Index(int i, int j) const {
#ifndef NDEBUG
    if (i < 0 || i >= n_ || j < i - kLower || j > i + kUpper || j < 0 || j >= n_)
      throw std::out_of_range("BandedSystem: entry (" + std::to_string(i) + ", " +
                              std::to_string(j) + ") is outside the band");
#endif
    return static_cast<std::size_t>(i) * kWidth + static_cast<std::size_t>(j - i + kLower);
  }

  int n_ = 0;
  std::vector<double> band_;
};

}  // namespace spinner::optimization
