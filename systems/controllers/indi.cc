#include "spinner/systems/controllers/indi.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>


#include "spinner/systems/framework/state.h"

namespace spinner::systems {

namespace {

// Discrete state (one group).
constexpr int kRpm = 0;         // [3] rpm_cmd
constexpr int kGyroFilter = 3;  // [4] (s1, s2) for x, then y
constexpr int kTauFilter = 7;   // [4]
constexpr int kPrevWf = 11;     // [2] w_f at the previous update
constexpr int kStarted = 13;    // [1] 1 after the first valid sample
constexpr int kUpdates = 14;
constexpr int kRejected = 15;
constexpr int kSaturated = 16;
constexpr int kWdotF = 17;      // [2]
constexpr int kTauF = 19;       // [2]
constexpr int kTauD = 21;       // [2]
constexpr int kThrust = 23;     // [3]
constexpr int kStateSize = 26;

void Check(bool ok, const char* field, const char* rule, double value) {
  if (!ok) {
    std::ostringstream os;
    os << "IndiParams: " << field << " must be " << rule << ", got " << value;
    throw std::invalid_argument(os.str());
  }
}

void Positive(double v, const char* field) {
  Check(std::isfinite(v) && v > 0.0, field, "finite and positive", v);
}

}  // namespace

void ValidateIndiParams(const IndiParams& p) {
  Check(std::isfinite(p.update_rate_hz) && p.update_rate_hz >= 200.0, "update_rate_hz",
        "finite and >= 200 Hz (the paper's INDI rate)", p.update_rate_hz);
  Positive(p.filter_cutoff_hz, "filter_cutoff_hz");
  Check(p.filter_cutoff_hz < 0.5 * p.update_rate_hz, "filter_cutoff_hz",
        "below the Nyquist frequency update_rate_hz / 2", p.filter_cutoff_hz);
  Positive(p.filter_damping, "filter_damping");
}

LowPassCoefficients CalcTustinLowPass(double cutoff_hz, double damping, double rate_hz) {
  const double w = 2.0 * M_PI * cutoff_hz;
  const double h = 1.0 / rate_hz;
  const double K = w / std::tan(0.5 * w * h);
  const double a0 = K * K + 2.0 * damping * w * K + w * w;
  LowPassCoefficients c;
  c.b0 = w * w / a0;
  c.b1 = 2.0 * w * w / a0;
  c.b2 = w * w / a0;
  c.a1 = (2.0 * w * w - 2.0 * K * K) / a0;
  c.a2 = (K * K - 2.0 * damping * w * K + w * w) / a0;
  return c;
}

double StepLowPass(const LowPassCoefficients& c, double x, double* s1, double* s2) {
  const double y = c.b0 * x + *s1;
  *s1 = c.b1 * x - c.a1 * y + *s2;
  *s2 = c.b2 * x - c.a2 * y;
  return y;
}

Indi::Indi(const vehicle::VehicleModel& model, const IndiParams& params)
    : model_(model), params_(params) {
  vehicle::ValidateVehicleModel(model_);
  ValidateIndiParams(params_);
  filter_ = CalcTustinLowPass(params_.filter_cutoff_hz, params_.filter_damping,
                              params_.update_rate_hz);
  allocation_ = model_.CalcAllocationMatrix();
  allocation_inverse_ = model_.CalcAllocationInverse();
  collective_direction_ = model_.CalcCollectiveSplit();
  u_min_n_ = model_.min_rotor_thrust_n();
  u_max_n_ = model_.max_rotor_thrust_n();

  DeclareVectorInputPort("thrusts_ref", 3);
  DeclareVectorInputPort("wdot_ref", 3);
  DeclareVectorInputPort("gyro", 3);
  DeclareVectorInputPort("rpm_meas", 3);
  Eigen::VectorXd initial = Eigen::VectorXd::Zero(kStateSize);
  initial.segment<3>(kRpm).setConstant(model_.min_rpm);
  initial.segment<3>(kThrust).setConstant(u_min_n_);
  DeclareDiscreteState(initial);
  DeclareVectorOutputPort("rpm_cmd", 3, &Indi::CalcRpm, OutputDependence::kStateOnly);
  DeclareVectorOutputPort("status", 3, &Indi::CalcStatus, OutputDependence::kStateOnly);
  if (params_.periodic) DeclarePeriodicDiscreteUpdateEvent(period_s(), 0.0, &Indi::Update);
}

Indi::Allocation Indi::Allocate(double collective_n, const Eigen::Vector2d& tau_xy_n_m) const {
  const Eigen::Vector3d& c = collective_direction_;
  double lo = 0.0, hi = 0.0;
  for (int i = 0; i < 3; ++i) {
    lo = std::max(lo, u_min_n_ / c[i]);
    hi = (i == 0) ? u_max_n_ / c[i] : std::min(hi, u_max_n_ / c[i]);
  }
  Allocation out;
  out.collective_n = std::min(std::max(collective_n, lo), hi);
  const Eigen::Vector3d a = out.collective_n * c;
  const Eigen::Vector3d b = allocation_inverse_ * Eigen::Vector3d(0.0, tau_xy_n_m.x(),
                                                                  tau_xy_n_m.y());
  double s = 1.0;
  for (int i = 0; i < 3; ++i) {
    if (a[i] + b[i] > u_max_n_) s = std::min(s, (u_max_n_ - a[i]) / b[i]);
    if (a[i] + b[i] < u_min_n_) s = std::min(s, (u_min_n_ - a[i]) / b[i]);
  }
  out.torque_scale = std::max(0.0, s);
  out.thrust_n = (a + out.torque_scale * b).cwiseMax(u_min_n_).cwiseMin(u_max_n_);
  out.saturated = out.collective_n != collective_n || out.torque_scale < 1.0;
  return out;
}

void Indi::Update(const Context& context, DiscreteValues* next) const {
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  Eigen::VectorXd& xn = next->get_mutable_vector(0);
  xn = x;
  xn[kUpdates] += 1.0;
  const Eigen::VectorXd& thrusts_ref = get_input_port(0).Eval(context);
  const Eigen::VectorXd& wdot_ref = get_input_port(1).Eval(context);
  const Eigen::VectorXd& gyro = get_input_port(2).Eval(context);
  const Eigen::VectorXd& rpm_meas = get_input_port(3).Eval(context);
  if (!(thrusts_ref.allFinite() && wdot_ref.allFinite() && gyro.allFinite() &&
        rpm_meas.allFinite())) {
    xn[kRejected] += 1.0;
    return;  // hold rpm_cmd and the filters
  }
  const IndiParams& p = params_;
  const Eigen::Vector3d u_m = model_.thrust_coeff_n_per_rpm2 * rpm_meas.cwiseAbs2();
  const Eigen::Vector2d tau_m = allocation_.bottomRows<2>() * u_m;
  const bool started = x[kStarted] != 0.0;
  Eigen::Vector2d wdot_f, tau_f;
  for (int a = 0; a < 2; ++a) {
    double* gs = &xn[kGyroFilter + 2 * a];
    double* ts = &xn[kTauFilter + 2 * a];
    if (!started) {  // steady state on the first sample: y = x
      gs[0] = (1.0 - filter_.b0) * gyro[a];
      gs[1] = (filter_.b2 - filter_.a2) * gyro[a];
      ts[0] = (1.0 - filter_.b0) * tau_m[a];
      ts[1] = (filter_.b2 - filter_.a2) * tau_m[a];
      xn[kPrevWf + a] = gyro[a];
    }
    const double w_f = StepLowPass(filter_, gyro[a], &gs[0], &gs[1]);
    wdot_f[a] = (w_f - xn[kPrevWf + a]) * p.update_rate_hz;
    xn[kPrevWf + a] = w_f;
    tau_f[a] = StepLowPass(filter_, tau_m[a], &ts[0], &ts[1]);
  }
  const Eigen::Vector2d J = model_.inertia_kg_m2.head<2>();
  const Eigen::Vector2d tau_d = tau_f + J.cwiseProduct(wdot_ref.head<2>() - wdot_f);  // Eq. 13
  const Allocation alloc = Allocate(thrusts_ref.sum(), tau_d);                      // Eq. 14
  const Eigen::Vector3d rpm = model_.CalcRpmForThrusts(alloc.thrust_n);
  if (!(alloc.thrust_n.allFinite() && xn.allFinite())) {  // overflow from absurd finite inputs
    xn = x;
    xn[kUpdates] += 1.0;
    xn[kRejected] += 1.0;
    return;
  }
  xn[kStarted] = 1.0;
  xn.segment<3>(kRpm) = rpm;
  xn.segment<2>(kWdotF) = wdot_f;
  xn.segment<2>(kTauF) = tau_f;
  xn.segment<2>(kTauD) = tau_d;
  xn.segment<3>(kThrust) = alloc.thrust_n;
  if (alloc.saturated) xn[kSaturated] += 1.0;
}

void Indi::CalcRpm(const Context& context, Eigen::VectorXd* y) const {
  *y = context.get_discrete_state(0).segment<3>(kRpm);
}

void Indi::CalcStatus(const Context& context, Eigen::VectorXd* y) const {
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  *y = Eigen::Vector3d(x[kUpdates], x[kRejected], x[kSaturated]);
}

Indi::Diagnostics Indi::GetDiagnostics(const Context& context) const {
  ValidateContext(context);
  const Eigen::VectorXd& x = context.get_discrete_state(0);
  Diagnostics d;
  d.updates = static_cast<std::int64_t>(x[kUpdates]);
  d.rejected = static_cast<std::int64_t>(x[kRejected]);
  d.saturated = static_cast<std::int64_t>(x[kSaturated]);
  d.wdot_f = x.segment<2>(kWdotF);
  d.tau_f = x.segment<2>(kTauF);
  d.tau_d = x.segment<2>(kTauD);
  d.thrust_cmd_n = x.segment<3>(kThrust);
  return d;
}

}  // namespace spinner::systems
