#include "spinner/optimization/minco.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace spinner::optimization {
namespace {

// F(k, q) = k! / (k - q)! for 0 <= q <= k <= 7, else 0.
constexpr double FallingFactorial(int k, int q) {
  if (q > k) return 0.0;
  double f = 1.0;
  for (int m = k - q + 1; m <= k; ++m) f *= m;
  return f;
}

std::string Num(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return buffer;
}

void CheckFinite(const char* name, const Eigen::Ref<const Eigen::Matrix3Xd>& m) {
  for (Eigen::Index c = 0; c < m.cols(); ++c)
    for (int r = 0; r < 3; ++r)
      if (!std::isfinite(m(r, c)))
        throw std::invalid_argument(std::string("Minco::Generate: ") + name + "(" +
                                    std::to_string(r) + ", " + std::to_string(c) + ") is " +
                                    Num(m(r, c)) + "; it must be finite");
}

}  // namespace

Minco::Minco(int order, int num_pieces) {
  if (order != 3 && order != 4)
    throw std::invalid_argument("Minco: order is " + std::to_string(order) +
                                "; it must be 3 (minimum jerk) or 4 (minimum snap)");
  order_ = order;
  Reset(num_pieces);
}

void Minco::Reset(int num_pieces) {
  if (num_pieces < 1)
    throw std::invalid_argument("Minco::Reset: num_pieces is " + std::to_string(num_pieces) +
                                "; it must be >= 1");
  num_pieces_ = num_pieces;
  const int n = 2 * order_ * num_pieces;
  if (order_ == 3)
    system3_.Resize(n);
  else
    system4_.Resize(n);
  durations_.assign(static_cast<std::size_t>(num_pieces), 0.0);
  starts_.assign(static_cast<std::size_t>(num_pieces), 0.0);
  coeffs_.assign(static_cast<std::size_t>(n) * 3, 0.0);
  total_duration_ = 0.0;
  solved_ = false;
}

void Minco::Generate(const Eigen::Ref<const Eigen::Matrix3Xd>& head,
                     const Eigen::Ref<const Eigen::Matrix3Xd>& tail,
                     const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
                     const Eigen::Ref<const Eigen::VectorXd>& durations) {
  solved_ = false;
  const char* state_names = order_ == 3 ? " (p, v, a)" : " (p, v, a, j)";
  if (head.cols() != order_)
    throw std::invalid_argument("Minco::Generate: head has " + std::to_string(head.cols()) +
                                " columns; it must have order = " + std::to_string(order_) +
                                state_names);
  if (tail.cols() != order_)
    throw std::invalid_argument("Minco::Generate: tail has " + std::to_string(tail.cols()) +
                                " columns; it must have order = " + std::to_string(order_) +
                                state_names);
  if (waypoints.cols() != num_pieces_ - 1)
    throw std::invalid_argument("Minco::Generate: waypoints has " +
                                std::to_string(waypoints.cols()) +
                                " columns; it must have num_pieces - 1 = " +
                                std::to_string(num_pieces_ - 1) + " (see Reset)");
  if (durations.size() != num_pieces_)
    throw std::invalid_argument("Minco::Generate: durations has " +
                                std::to_string(durations.size()) +
                                " entries; it must have num_pieces = " +
                                std::to_string(num_pieces_) + " (see Reset)");
  CheckFinite("head", head);
  CheckFinite("tail", tail);
  CheckFinite("waypoints", waypoints);
  for (int i = 0; i < num_pieces_; ++i)
    if (!(durations[i] > 0.0) || !std::isfinite(durations[i]))
      throw std::invalid_argument("Minco::Generate: durations[" + std::to_string(i) + "] is " +
                                  Num(durations[i]) + "; it must be finite and > 0");
  if (order_ == 3)
    Solve<3>(&system3_, head, tail, waypoints, durations);
  else
    Solve<4>(&system4_, head, tail, waypoints, durations);
  solved_ = true;
}

template <int S>
void Minco::Solve(BandedSystem<2 * S, 2 * S>* system,
                  const Eigen::Ref<const Eigen::Matrix3Xd>& head,
                  const Eigen::Ref<const Eigen::Matrix3Xd>& tail,
                  const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
                  const Eigen::Ref<const Eigen::VectorXd>& durations) {
  constexpr int kN = 2 * S;  // coefficients per piece
  const int m_pieces = num_pieces_;
  BandedSystem<kN, kN>& a = *system;
  double* b = coeffs_.data();  // right-hand sides, then the normalized solution d
  a.Reset();
  std::fill(coeffs_.begin(), coeffs_.end(), 0.0);

  double start = 0.0;
  for (int i = 0; i < m_pieces; ++i) {
    durations_[static_cast<std::size_t>(i)] = durations[i];
    starts_[static_cast<std::size_t>(i)] = start;
    start += durations[i];
  }
  total_duration_ = start;

  // Head: q! d_{0,q} = T_0^q head_q.
  {
    double tq = 1.0;
    for (int q = 0; q < S; ++q) {
      a(q, q) = FallingFactorial(q, q);
      for (int c = 0; c < 3; ++c) b[q * 3 + c] = tq * head(c, q);
      tq *= durations[0];
    }
  }
  // Joints: the continuity row of order q between pieces i and i+1.
  auto continuity = [&a](int row, int col_i, int col_next, int q, double rho) {
    for (int k = q; k < kN; ++k) a(row, col_i + k) = FallingFactorial(k, q);
    double rho_q = 1.0;
    for (int e = 0; e < q; ++e) rho_q *= rho;
    a(row, col_next + q) = -rho_q * FallingFactorial(q, q);
  };
  for (int i = 0; i + 1 < m_pieces; ++i) {
    const int r0 = S + kN * i, col_i = kN * i, col_next = kN * (i + 1);
    const double rho = durations[i] / durations[i + 1];
    for (int m = 0; m + 1 < S; ++m) continuity(r0 + m, col_i, col_next, S + m, rho);
    const int r_pos = r0 + S - 1;
    for (int k = 0; k < kN; ++k) a(r_pos, col_i + k) = 1.0;
    for (int c = 0; c < 3; ++c) b[r_pos * 3 + c] = waypoints(c, i);
    for (int q = 0; q < S; ++q) continuity(r0 + S + q, col_i, col_next, q, rho);
  }
  // Tail, orders s-1..0: sum_k F(k,q) d_{M-1,k} = T^q tail_q.
  {
    const int r0 = S + kN * (m_pieces - 1), col = kN * (m_pieces - 1);
    const double t_last = durations[m_pieces - 1];
    for (int m = 0; m < S; ++m) {
      const int q = S - 1 - m;
      for (int k = q; k < kN; ++k) a(r0 + m, col + k) = FallingFactorial(k, q);
      double tq = 1.0;
      for (int e = 0; e < q; ++e) tq *= t_last;
      for (int c = 0; c < 3; ++c) b[(r0 + m) * 3 + c] = tq * tail(c, q);
    }
  }

  a.Factorize();
  a.template Solve<3>(b);

  // d_{i,k} -> c_{i,k} = d_{i,k} / T_i^k.
  for (int i = 0; i < m_pieces; ++i) {
    const double inv_t = 1.0 / durations[i];
    double scale = 1.0;
    double* piece = b + static_cast<std::ptrdiff_t>(i) * kN * 3;
    for (int k = 0; k < kN; ++k) {
      for (int c = 0; c < 3; ++c) piece[k * 3 + c] *= scale;
      scale *= inv_t;
    }
  }
}

template void Minco::Solve<3>(BandedSystem<6, 6>*, const Eigen::Ref<const Eigen::Matrix3Xd>&,
                              const Eigen::Ref<const Eigen::Matrix3Xd>&,
                              const Eigen::Ref<const Eigen::Matrix3Xd>&,
                              const Eigen::Ref<const Eigen::VectorXd>&);
template void Minco::Solve<4>(BandedSystem<8, 8>*, const Eigen::Ref<const Eigen::Matrix3Xd>&,
                              const Eigen::Ref<const Eigen::Matrix3Xd>&,
                              const Eigen::Ref<const Eigen::Matrix3Xd>&,
                              const Eigen::Ref<const Eigen::VectorXd>&);

void Minco::RequireSolved(const char* who) const {
  if (!solved_)
    throw std::logic_error(std::string("Minco::") + who +
                           ": no trajectory (call Generate successfully first)");
}

void Minco::CheckPiece(const char* who, int piece) const {
  if (piece < 0 || piece >= num_pieces_)
    throw std::out_of_range(std::string("Minco::") + who + ": piece " + std::to_string(piece) +
                            " not in [0, " + std::to_string(num_pieces_) + ")");
}

double Minco::duration(int piece) const {
  CheckPiece("duration", piece);
  return durations_[static_cast<std::size_t>(piece)];
}

Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>> Minco::coefficients(int piece) const {
  CheckPiece("coefficients", piece);
  const int n = num_coefficients();
  return Eigen::Map<const Eigen::Matrix<double, 3, Eigen::Dynamic>>(
      coeffs_.data() + static_cast<std::ptrdiff_t>(piece) * n * 3, 3, n);
}

int Minco::Locate(double t, double* local_t) const {
  if (t <= 0.0) {
    *local_t = 0.0;
    return 0;
  }
  if (t >= total_duration_) {
    *local_t = durations_.back();
    return num_pieces_ - 1;
  }
  // Last piece whose start is <= t.
  const auto it = std::upper_bound(starts_.begin(), starts_.end(), t);
  const int i = static_cast<int>(it - starts_.begin()) - 1;
  *local_t = std::min(t - starts_[static_cast<std::size_t>(i)],
                      durations_[static_cast<std::size_t>(i)]);
  return i;
}

Eigen::Vector3d Minco::Eval(double t, int derivative_order) const {
  RequireSolved("Eval");
  if (std::isnan(t)) throw std::invalid_argument("Minco::Eval: t is nan");
  if (derivative_order < 0)
    throw std::invalid_argument("Minco::Eval: derivative_order is " +
                                std::to_string(derivative_order) + "; it must be >= 0");
  const int n = num_coefficients();
  if (derivative_order >= n) return Eigen::Vector3d::Zero();
  double tau = 0.0;
  const int i = Locate(t, &tau);
  const double* c = coeffs_.data() + static_cast<std::ptrdiff_t>(i) * n * 3;
  // Horner on sum_{k>=r} F(k,r) c_k tau^(k-r).
  Eigen::Vector3d value = Eigen::Vector3d::Zero();
  for (int k = n - 1; k >= derivative_order; --k) {
    const double f = FallingFactorial(k, derivative_order);
    for (int a = 0; a < 3; ++a) value[a] = value[a] * tau + f * c[k * 3 + a];
  }
  return value;
}

MincoSample Minco::EvalSample(double t) const {
  MincoSample s;
  s.position = Eval(t, 0);
  s.velocity = Eval(t, 1);
  s.acceleration = Eval(t, 2);
  s.jerk = Eval(t, 3);
  s.snap = Eval(t, 4);
  return s;
}

double Minco::PieceCost(int piece) const {
  RequireSolved("PieceCost");
  CheckPiece("PieceCost", piece);
  const int s = order_, n = num_coefficients();
  const double* c = coeffs_.data() + static_cast<std::ptrdiff_t>(piece) * n * 3;
  const double t = durations_[static_cast<std::size_t>(piece)];
  double cost = 0.0;
  for (int k = s; k < n; ++k) {
    for (int l = s; l < n; ++l) {
      const int e = k + l - 2 * s + 1;
      const double dot = c[k * 3] * c[l * 3] + c[k * 3 + 1] * c[l * 3 + 1] +
                         c[k * 3 + 2] * c[l * 3 + 2];
      cost += FallingFactorial(k, s) * FallingFactorial(l, s) * dot * std::pow(t, e) / e;
    }
  }
  return cost;
}

double Minco::Cost() const {
  RequireSolved("Cost");
  double cost = 0.0;
  for (int i = 0; i < num_pieces_; ++i) cost += PieceCost(i);
  return cost;
}

}  // namespace spinner::optimization
