#include "spinner/physics/wind_field.h"

#include <cmath>
#include <random>
#include <stdexcept>
#include <string>

namespace spinner::physics {

namespace {

void Check(bool ok, const std::string& field, const char* rule) {
  if (!ok) throw std::invalid_argument("WindFieldParams: " + field + " must be " + rule);
}

// One-sided Dryden spectra (see the header); `component` 0 = u, 1 = v, 2 = w.
double DrydenPsd(int component, double omega, double sigma, double L, double V) {
  const double x = L * omega / V;
  if (component == 0) return sigma * sigma * (2.0 * L / (M_PI * V)) / (1.0 + x * x);
  const double d = 1.0 + x * x;
  return sigma * sigma * (L / (M_PI * V)) * (1.0 + 3.0 * x * x) / (d * d);
}

}  // namespace

void ValidateWindFieldParams(const WindFieldParams& p) {
  Check(p.constant_m_s.allFinite(), "constant_m_s", "finite");
  const FanJetParams& j = p.jet;
  Check(j.position_m.allFinite(), "jet.position_m", "finite");
  Check(j.direction.allFinite() && j.direction.norm() > 1e-9, "jet.direction", "finite, non-zero");
  Check(std::isfinite(j.diameter_m) && j.diameter_m > 0, "jet.diameter_m", "positive");
  Check(std::isfinite(j.reference_distance_m) && j.reference_distance_m > 0,
        "jet.reference_distance_m", "positive");
  Check(std::isfinite(j.reference_speed_m_s) && j.reference_speed_m_s >= 0,
        "jet.reference_speed_m_s", ">= 0");
  Check(std::isfinite(j.on_time_s), "jet.on_time_s", "finite");
  Check(std::isfinite(j.rise_time_s) && j.rise_time_s >= 0, "jet.rise_time_s", ">= 0");
  Check(std::isfinite(j.decay_constant) && j.decay_constant > 0, "jet.decay_constant", "positive");
  Check(std::isfinite(j.spreading_rate) && j.spreading_rate > 0, "jet.spreading_rate",
        "positive");
  const DrydenParams& d = p.dryden;
  for (int i = 0; i < 3; ++i) {
    Check(std::isfinite(d.sigma_m_s[i]) && d.sigma_m_s[i] >= 0, "dryden.sigma_m_s", ">= 0");
    Check(std::isfinite(d.length_scale_m[i]) && d.length_scale_m[i] > 0,
          "dryden.length_scale_m", "positive");
  }
  Check(std::isfinite(d.convection_speed_m_s) && d.convection_speed_m_s > 0,
        "dryden.convection_speed_m_s", "positive");
  Check(d.num_modes >= 1, "dryden.num_modes", ">= 1");
}

WindField::WindField(const WindFieldParams& params, std::uint64_t seed) : params_(params) {
  ValidateWindFieldParams(params_);
  params_.jet.direction.normalize();
  // Turbulence axes: along the mean wind's horizontal direction (x_W in calm air).
  Eigen::Vector3d e_u(params_.constant_m_s.x(), params_.constant_m_s.y(), 0.0);
  e_u = e_u.norm() > 1e-9 ? e_u.normalized() : Eigen::Vector3d::UnitX();
  axes_.col(0) = e_u;
  axes_.col(1) = Eigen::Vector3d::UnitZ().cross(e_u);
  axes_.col(2) = Eigen::Vector3d::UnitZ();

  const DrydenParams& d = params_.dryden;
  std::mt19937_64 gen(seed);
  std::uniform_real_distribution<double> unit(0.0, 1.0);
  const int n = d.num_modes;
  const double V = d.convection_speed_m_s;
  for (int c = 0; c < 3; ++c) {
    const double L = d.length_scale_m[c];
    const double lo = std::log(1e-3 * V / L), hi = std::log(1e3 * V / L);
    double variance = 0.0;
    auto& modes = modes_[c];
    modes.reserve(static_cast<size_t>(n));
    for (int k = 0; k < n; ++k) {
      const double a = std::exp(lo + (hi - lo) * k / n);
      const double b = std::exp(lo + (hi - lo) * (k + 1) / n);
      const double omega = a + (b - a) * unit(gen);
      const double power = DrydenPsd(c, omega, 1.0, L, V) * (b - a);  // per unit sigma^2
      modes.push_back({omega, std::sqrt(2.0 * power), 2.0 * M_PI * unit(gen)});
      variance += power;
    }
    // Exactly sigma^2 (the bins cover all but ~0.1% of the spectrum).
    const double scale = d.sigma_m_s[c] / std::sqrt(variance);
    for (Mode& m : modes) m.amplitude *= scale;
  }

  DeclareVectorInputPort("position", 3);
  DeclareVectorOutputPort("wind", 3, &WindField::CalcOutput);
}

Eigen::Vector3d WindField::CalcJet(double t, const Eigen::Vector3d& p_W) const {
  const FanJetParams& j = params_.jet;
  if (!j.enabled || t <= j.on_time_s) return Eigen::Vector3d::Zero();
  double s = 1.0;
  if (j.rise_time_s > 0.0 && t < j.on_time_s + j.rise_time_s) {
    const double tau = (t - j.on_time_s) / j.rise_time_s;
    s = tau * tau * (3.0 - 2.0 * tau);
  }
  const Eigen::Vector3d d = p_W - j.position_m;
  const double x = d.dot(j.direction);
  if (x <= 0.0) return Eigen::Vector3d::Zero();
  const double r2 = (d - x * j.direction).squaredNorm();
  const double x_c = j.decay_constant * j.diameter_m;
  const double x_ref = j.reference_distance_m;
  const double u_c =
      j.reference_speed_m_s * std::sqrt(x_ref * x_ref + x_c * x_c) / std::sqrt(x * x + x_c * x_c);
  const double half = 0.5 * j.diameter_m;
  const double r_h2 = j.spreading_rate * j.spreading_rate * x * x + half * half;
  return s * u_c * std::exp(-M_LN2 * r2 / r_h2) * j.direction;
}

Eigen::Vector3d WindField::CalcTurbulence(double t, const Eigen::Vector3d& p_W) const {
  const DrydenParams& d = params_.dryden;
  if (!d.enabled) return Eigen::Vector3d::Zero();
  const double tau = t - p_W.dot(axes_.col(0)) / d.convection_speed_m_s;
  Eigen::Vector3d uvw;
  for (int c = 0; c < 3; ++c) {
    double sum = 0.0;
    for (const Mode& m : modes_[c]) sum += m.amplitude * std::cos(m.omega * tau + m.phase);
    uvw[c] = sum;
  }
  return axes_ * uvw;
}

Eigen::Vector3d WindField::CalcWind(double t, const Eigen::Vector3d& p_W) const {
  return params_.constant_m_s + CalcJet(t, p_W) + CalcTurbulence(t, p_W);
}

void WindField::CalcOutput(const systems::Context& context, Eigen::VectorXd* y) const {
  *y = CalcWind(context.get_time(), get_input_port(0).Eval(context));
}

}  // namespace spinner::physics
