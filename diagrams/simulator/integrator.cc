#include "spinner/diagrams/simulator/integrator.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace spinner::systems {

Integrator::~Integrator() = default;

void Integrator::Initialize(const System& system, Context* context) {
  system.ValidateContext(*context);
  system_ = &system;
  context_ = context;
  num_states_ = context->num_continuous_states();
  max_constraint_error_ = 0.0;
  const int nw = witnesses_ != nullptr ? witnesses_->size() : 0;
  g1_.resize(nw);
  g_trial_.resize(nw);
  triggered_.clear();
  triggered_.reserve(static_cast<size_t>(nw));
  DoInitialize();
}

double Integrator::StepNoFurtherThan(double t_target) {
  if (context_ == nullptr) {
    throw std::logic_error("Integrator '" + name() + "': StepNoFurtherThan before Initialize");
  }
  if (!(t_target > context_->get_time())) {
    throw std::logic_error("Integrator '" + name() + "': StepNoFurtherThan(" +
                           std::to_string(t_target) + ") is not after the current time " +
                           std::to_string(context_->get_time()));
  }
  triggered_.clear();
  const double t = DoStep(t_target);
  ++stats_.steps;
  return t;
}

void Integrator::Reinitialize() {
  ++stats_.reinitializations;
  DoReinitialize();
}

void Integrator::EvalDerivatives(double t, const Eigen::Ref<const Eigen::VectorXd>& x,
                                 Eigen::VectorXd* xdot) {
  context_->SetTime(t);
  context_->get_mutable_continuous_state_vector() = x;
  EvalDerivativesAtContext(xdot);
}

void Integrator::EvalDerivativesAtContext(Eigen::VectorXd* xdot) {
  const ContinuousState& x = context_->get_continuous_state();
  ContinuousState d(xdot->data(), x.num_q(), x.num_v(), x.num_z());
  system_->CalcTimeDerivatives(*context_, &d);
  ++stats_.rhs_evals;
}

void Integrator::EvalDerivativesAt(double t, const double* x, double* xdot) {
  context_->SetTime(t);
  context_->get_mutable_continuous_state_vector() = Eigen::Map<const Eigen::VectorXd>(x, num_states_);
  const ContinuousState& state = context_->get_continuous_state();
  ContinuousState d(xdot, state.num_q(), state.num_v(), state.num_z());
  system_->CalcTimeDerivatives(*context_, &d);
}

void Integrator::EvalWitnessesAt(double t, const double* x, double* g) {
  context_->SetTime(t);
  context_->get_mutable_continuous_state_vector() = Eigen::Map<const Eigen::VectorXd>(x, num_states_);
  witnesses_->Eval(*context_, g);
}

bool Integrator::ApplyProjection() {
  if (!system_->HasStateProjection()) return false;
  max_constraint_error_ = std::max(max_constraint_error_, system_->CalcConstraintError(*context_));
  system_->ProjectState(context_);
  ++stats_.projections;
  return true;
}

void Integrator::EvalWitnesses(Eigen::VectorXd* g) const {
  if (witnesses_ != nullptr && witnesses_->size() > 0) witnesses_->Eval(*context_, g->data());
}

void Integrator::HermiteState(double s, double t0, double t1, const Eigen::VectorXd& x0,
                              const Eigen::VectorXd& f0, const Eigen::VectorXd& x1,
                              const Eigen::VectorXd& f1) {
  const double h = t1 - t0;
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s;
  const double h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  context_->SetTime(t0 + s * h);
  context_->get_mutable_continuous_state_vector() =
      h00 * x0 + (h10 * h) * f0 + h01 * x1 + (h11 * h) * f1;
}

bool Integrator::LocateWitnessCrossing(double t0, const Eigen::VectorXd& x0,
                                       const Eigen::VectorXd& f0, double t1,
                                       const Eigen::VectorXd& x1, const Eigen::VectorXd& f1,
                                       const Eigen::VectorXd& g0) {
  triggered_.clear();
  const int nw = witnesses_ != nullptr ? witnesses_->size() : 0;
  if (nw == 0) return false;
  EvalWitnesses(&g1_);  // the context is at (t1, x1)
  double s_first = 2.0;
  for (int i = 0; i < nw; ++i) {
    if (!witnesses_->Triggers(i, g0[i], g1_[i])) continue;
    // Illinois (modified regula falsi) on g_i along the interpolant; the
    // bracket [lo, hi] keeps g(lo) on the old side and g(hi) crossed.
    double lo = 0.0, hi = 1.0, glo = g0[i], ghi = g1_[i];
    int side = 0;
    const double tol = 1e-15 * std::max(1.0, std::abs(t1)) / std::max(t1 - t0, 1e-300);
    for (int iter = 0; iter < 200 && hi - lo > tol; ++iter) {
      double s = (glo == ghi) ? 0.5 * (lo + hi) : lo + (hi - lo) * glo / (glo - ghi);
      if (!(s > lo && s < hi)) s = 0.5 * (lo + hi);
      HermiteState(s, t0, t1, x0, f0, x1, f1);
      EvalWitnesses(&g_trial_);
      const double gs = g_trial_[i];
      if (witnesses_->Triggers(i, glo, gs)) {
        hi = s;
        ghi = gs;
        if (side == -1) glo *= 0.5;
        side = -1;
      } else {
        lo = s;
        glo = gs;
        if (side == +1) ghi *= 0.5;
        side = +1;
      }
    }
    if (hi < s_first - tol) {
      s_first = hi;
      triggered_.clear();
      triggered_.push_back(i);
    } else if (std::abs(hi - s_first) <= tol) {
      triggered_.push_back(i);
    }
  }
  if (triggered_.empty()) {
    context_->SetTime(t1);
    context_->get_mutable_continuous_state_vector() = x1;
    return false;
  }
  if (s_first >= 1.0) {
    context_->SetTime(t1);
    context_->get_mutable_continuous_state_vector() = x1;
  } else {
    HermiteState(s_first, t0, t1, x0, f0, x1, f1);
  }
  return true;
}

}  // namespace spinner::systems
