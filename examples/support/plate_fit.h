#pragma once
/// @file
/// The anti-torque plate model's two coefficients (physics/anti_torque_plate.h: the crossflow
/// drag coefficient C_D and the swirl ratio k_s) fitted to measured steady yaw rates, for
/// spinner-plates.
///
/// The model's yaw rate at plate width w is the plant's quasi-static steady spin
/// (SpinnerPlant::CalcSteadyYawRate) with plates of width w and coefficients (C_D, k_s).
/// FitPlates minimises sum_i ln(r_model(w_i) / r_measured_i)^2 over x = (ln C_D, ln k_s) by
/// Levenberg-Marquardt (forward-difference Jacobian, step 1e-6; lambda from 1e-3, /3 on an
/// accepted step, x4 on a rejected one, 20 tries per iteration), from (drag0, swirl0), for at
/// most 60 iterations. It stops, converged, when the squared residual is below 1e-20 or an
/// accepted step is shorter than 1e-10; it stops, not converged, when no step reduces the
/// residual or at the iteration limit. A width at which the model has no steady spin counts as
/// a residual of 10.
///
/// @throws std::runtime_error if the coefficients are not finite or |ln error| >= 1 at the end.

#include <string>
#include <vector>

#include "spinner/physics/spinner_params.h"
#include "spinner/study/results.h"

namespace spinner::examples {

struct PlateFit {
  double drag = 0, swirl = 0;       ///< C_D, k_s
  int iterations = 0;               ///< Levenberg-Marquardt iterations taken
  bool converged = false;
  std::string stop_reason;          ///< why it stopped (see the file comment)
  std::vector<double> model_rad_s;  ///< the fitted model's rate at each width
};

/// `vehicle` with plates of `width_mm` and the coefficients (drag, swirl).
physics::SpinnerParams WithPlate(physics::SpinnerParams vehicle, double width_mm, double drag, double swirl);

/// The widest plate the vehicle takes, mm: twice its smallest hub radius (a plate centred on
/// the rotor axis must not reach the vehicle's centre; physics::ValidateSpinnerParams).
double MaxPlateWidthMm(const physics::SpinnerParams& vehicle);

/// The quasi-static steady yaw rate of WithPlate(...). @throws std::runtime_error if there is none.
double QuasiStaticRate(const physics::SpinnerParams& vehicle, double width_mm, double drag, double swirl);

/// The quasi-static rate at `n` widths evenly from lo_mm to hi_mm: {widths, rates}, NaN where
/// the model has no steady spin.
std::vector<std::vector<double>> SweepWidths(const physics::SpinnerParams& vehicle, double lo_mm, double hi_mm,
                                             int n, double drag, double swirl);

/// results.json's `fit`: the coefficients, what they mean, the method, the plate's physical
/// reading at `width_mm` (the hover induced velocity v_i, the swirl speed k_s v_i, the swirl
/// that momentum theory gives), the model's rate at each of `widths` (keys: their names),
/// iterations, convergence, and the leave-one-out fit.
void SetPlateFitResults(study::Results* results, const physics::SpinnerParams& vehicle, const PlateFit& fit,
                        const PlateFit& leave_one_out, const std::vector<std::string>& widths, double width_mm,
                        bool fitted);

PlateFit FitPlates(const physics::SpinnerParams& vehicle, const std::vector<double>& widths_mm,
                   const std::vector<double>& rates_rad_s, double drag0, double swirl0);

}  // namespace spinner::examples
