#pragma once
/// @file
/// How a take-off from the ground spins up (spinner-plates), from a sampled record of the yaw
/// rate r(t) and the altitude z(t):
///
///   steady_rad_s, steady_std   mean and standard deviation of r over the samples with
///                              t >= end_s - window_s (less 1e-9): the steady spin;
///   takeoff_s                  the first sample with z > lift_off_m (the feet clear of the
///                              ground); NaN if it never lifts off;
///   spin_up_s                  from takeoff_s to the first sample after it with
///                              r >= fraction * steady_rad_s; NaN if none.
///
/// @throws std::invalid_argument if the sizes differ or no sample lies in the window.

#include <vector>

namespace spinner::examples {

struct SpinUp {
  double steady_rad_s = 0, steady_std = 0, takeoff_s = 0, spin_up_s = 0;
};

SpinUp CalcSpinUp(const std::vector<double>& t, const std::vector<double>& yaw_rate,
                  const std::vector<double>& altitude, double end_s, double window_s, double fraction,
                  double lift_off_m);

}  // namespace spinner::examples
