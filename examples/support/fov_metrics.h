#pragma once
/// @file
/// Field-of-view metrics of a LiDAR's beams (the FoV study's measures).
///
/// Directions are unit vectors in the gravity-aligned frame at the sensor
/// (the axes of W, the origin at the sensor), each with the time its pulse
/// was fired. Elevation is measured from the horizontal plane, azimuth about z.
///  - Sphere coverage: for each cell of an EqualAreaSphereGrid, the first time
///    a direction fell in it; the coverage at time t is the fraction of all the
///    sphere's cells first hit before t.
///  - Vertical FoV per direction: in azimuth bins (fixed world azimuths), the
///    elevation extent max - min of the directions fired within [0, window),
///    averaged over the bins. With the window one spin period (one frame for a
///    static sensor) this is what a direction "sees" of the vertical.
///  - Duty cycle per elevation: for directions on a grid of elevations and
///    azimuths, the fraction of sample times t_k at which the direction lies in
///    the sensor's instantaneous field of view (the elevation band of
///    Lidar::InFieldOfView in S, with X_WS(t_k) given) -- its mean over
///    azimuths, and its worst and best azimuth.
///  - The analytic vertical FoV of a static sensor tilted about a horizontal
///    axis, averaged over world azimuths.

#include <vector>

#include <Eigen/Core>

#include "examples/support/sphere_grid.h"

namespace spinner::systems {
class Lidar;
}  // namespace spinner::systems

namespace spinner::examples {

struct DirectionSample {
  float t;        ///< s
  float x, y, z;  ///< unit, gravity-aligned
};

/// Per cell, the first time a direction fell in it (+inf: never).
std::vector<double> CalcFirstHitTimes(const EqualAreaSphereGrid& grid, const std::vector<DirectionSample>& dirs);
/// The fraction of cells with a first hit before t.
double CalcCoverageAt(const std::vector<double>& first_hit_times, double t);

/// The mean over azimuth bins of the elevation extent (deg) of the directions
/// fired in [0, window_s); extent_by_bin_deg (optional) gets each bin's.
double CalcVerticalFovPerDirection(const std::vector<DirectionSample>& dirs, double window_s, double azimuth_bin_deg,
                                   std::vector<double>* extent_by_bin_deg = nullptr);

struct DutyCycle {
  std::vector<double> elevation_deg;  ///< the rows
  std::vector<double> mean, worst, best;
};
/// Rows every elevation_step_deg from -90 to 90, azimuths every azimuth_step_deg;
/// R_WS holds the sensor's orientation at the sample times.
DutyCycle CalcDutyCycle(const systems::Lidar& lidar, const std::vector<Eigen::Matrix3d>& R_WS, double elevation_step_deg,
                        double azimuth_step_deg);

/// The vertical FoV (deg) of a static sensor whose band is e_lo..e_hi (deg) in
/// its own frame, tilted by tilt_deg, averaged over world azimuths a: at a the
/// band is [asin(sin e_lo / M), asin(sin e_hi / M)] - psi, M = sqrt(cos^2 tilt
/// + sin^2 tilt cos^2 a). 59 deg level; 60.43 deg for the Mid-360 tilted 15 deg
/// (59 along the tilt, 61.9 across it).
double CalcAnalyticStaticVerticalFov(double tilt_deg, double e_lo_deg, double e_hi_deg);

}  // namespace spinner::examples
