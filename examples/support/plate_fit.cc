#include "examples/support/plate_fit.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <Eigen/LU>

#include "spinner/physics/spinner_plant.h"

namespace spinner::examples {

physics::SpinnerParams WithPlate(physics::SpinnerParams p, double width_mm, double drag, double swirl) {
  p.plates_enabled = true;
  p.plate.width_m = 1e-3 * width_mm;
  p.plate.crossflow_drag_coeff = drag;
  p.plate.swirl_ratio = swirl;
  return p;
}

double MaxPlateWidthMm(const physics::SpinnerParams& vehicle) {
  double hub_m = std::numeric_limits<double>::infinity();
  for (const Eigen::Vector2d& xy : vehicle.rotor_xy_m) hub_m = std::min(hub_m, xy.norm());
  return 2e3 * hub_m;
}

double QuasiStaticRate(const physics::SpinnerParams& vehicle, double width_mm, double drag, double swirl) {
  return physics::SpinnerPlant(WithPlate(vehicle, width_mm, drag, swirl)).CalcSteadyYawRate();
}

std::vector<std::vector<double>> SweepWidths(const physics::SpinnerParams& vehicle, double lo_mm, double hi_mm,
                                             int n, double drag, double swirl) {
  std::vector<std::vector<double>> sweep(2);
  for (int k = 0; k < n; ++k) {
    sweep[0].push_back(lo_mm + (hi_mm - lo_mm) * k / (n - 1));
    try {
      sweep[1].push_back(QuasiStaticRate(vehicle, sweep[0].back(), drag, swirl));
    } catch (const std::exception&) {
      sweep[1].push_back(std::numeric_limits<double>::quiet_NaN());
    }
  }
  return sweep;
}

void SetPlateFitResults(study::Results* results, const physics::SpinnerParams& v, const PlateFit& fit,
                        const PlateFit& loo, const std::vector<std::string>& widths, double width_mm, bool fitted) {
  const physics::SpinnerPlant plant(WithPlate(v, width_mm, fit.drag, fit.swirl));
  const double thrust = v.mass_kg * v.gravity_m_s2 / 3.0;
  const double v_i = plant.rotor_aero().CalcInducedVelocity(thrust);
  const double momentum_swirl =
      v.torque_coeff_m * thrust / (v.air_density_kg_m3 * plant.rotor_aero().disk_area_m2() * v_i * 0.6 * v.rotor_radius_m);
  study::Results f, quasi;
  f.Set("crossflow_drag_coeff", fit.drag);
  f.Set("swirl_ratio", fit.swirl);
  f.Set("meaning.crossflow_drag_coeff",
        "C_D: normal-force coefficient of each plate half, N = 1/2 rho C_D (S/2) |c| c for crossflow c (a flat plate "
        "broadside has 1.2-2)");
  f.Set("meaning.swirl_ratio",
        "k_s: the rotor wake's swirl speed at the plate over the rotor's induced velocity, v_t = k_s v_i; damping ~ "
        "C_D k_s w, recovered torque ~ C_D k_s^2 w^2");
  f.Set("method", fitted ? "Levenberg-Marquardt on ln(rate / paper) of the plant's quasi-static steady yaw rate at "
                           "the three widths"
                         : "not fitted: spinner.plates coefficients");
  f.Set("swirl_speed_m_s", fit.swirl * v_i);
  f.Set("momentum_theory_swirl_speed_m_s", momentum_swirl);
  f.Set("induced_velocity_m_s", v_i);
  for (size_t i = 0; i < widths.size() && i < fit.model_rad_s.size(); ++i) quasi.Set(widths[i], fit.model_rad_s[i]);
  f.Set("quasi_static_yaw_rate_rad_s", quasi);
  f.Set("iterations", fit.iterations);
  f.Set("converged", fit.converged);
  f.Set("stop_reason", fit.stop_reason);
  f.Set("leave_one_out.crossflow_drag_coeff", loo.drag);
  f.Set("leave_one_out.swirl_ratio", loo.swirl);
  f.Set("leave_one_out.iterations", loo.iterations);
  f.Set("leave_one_out.converged", loo.converged);
  results->Set("fit", f);
}

PlateFit FitPlates(const physics::SpinnerParams& vehicle, const std::vector<double>& widths,
                   const std::vector<double>& targets, double drag0, double swirl0) {
  const int n = static_cast<int>(widths.size());
  auto residuals = [&](const Eigen::Vector2d& x) {
    Eigen::VectorXd r(n);
    for (int i = 0; i < n; ++i) {
      double rate = -1.0;
      try {
        rate = QuasiStaticRate(vehicle, widths[static_cast<size_t>(i)], std::exp(x[0]), std::exp(x[1]));
      } catch (const std::runtime_error&) {
      }
      r[i] = rate > 0.0 ? std::log(rate / targets[static_cast<size_t>(i)]) : 10.0;
    }
    return r;
  };
  Eigen::Vector2d x(std::log(drag0), std::log(swirl0));
  Eigen::VectorXd r = residuals(x);
  double lambda = 1e-3;
  PlateFit fit;
  fit.stop_reason = "iteration limit (60)";
  for (; fit.iterations < 60; ++fit.iterations) {
    if (r.squaredNorm() <= 1e-20) {
      fit.converged = true;
      fit.stop_reason = "squared residual below 1e-20";
      break;
    }
    Eigen::MatrixXd J(n, 2);
    for (int j = 0; j < 2; ++j) {
      Eigen::Vector2d xj = x;
      xj[j] += 1e-6;
      J.col(j) = (residuals(xj) - r) / 1e-6;
    }
    const Eigen::Matrix2d A = J.transpose() * J;
    const Eigen::Vector2d g = J.transpose() * r;
    bool improved = false, tiny = false;
    for (int tries = 0; tries < 20 && !improved; ++tries) {
      Eigen::Matrix2d damped = A;
      damped.diagonal() *= 1.0 + lambda;
      const Eigen::Vector2d step = -damped.lu().solve(g);
      const Eigen::VectorXd r_new = residuals(x + step);
      if (r_new.squaredNorm() < r.squaredNorm()) {
        x += step;
        r = r_new;
        lambda = std::max(lambda / 3.0, 1e-9);
        improved = true;
        tiny = step.norm() < 1e-10;
      } else {
        lambda *= 4.0;
      }
    }
    if (!improved) {
      fit.stop_reason = "no step reduces the residual";
      break;
    }
    if (tiny) {
      ++fit.iterations;  // this one counts
      fit.converged = true;
      fit.stop_reason = "step below 1e-10";
      break;
    }
  }
  fit.drag = std::exp(x[0]);
  fit.swirl = std::exp(x[1]);
  if (!std::isfinite(fit.drag) || !std::isfinite(fit.swirl) || !(r.norm() < 1.0)) {
    throw std::runtime_error("the plate fit did not converge (C_D " + std::to_string(fit.drag) + ", k_s " +
                             std::to_string(fit.swirl) + ", |ln error| " + std::to_string(r.norm()) + ")");
  }
  for (int i = 0; i < n; ++i) fit.model_rad_s.push_back(targets[static_cast<size_t>(i)] * std::exp(r[i]));
  return fit;
}

}  // namespace spinner::examples
