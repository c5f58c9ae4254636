#include "examples/support/fov_metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include "spinner/systems/sensors/lidar.h"

namespace spinner::examples {
namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180.0;

double ElevationDeg(double x, double y, double z) { return std::atan2(z, std::hypot(x, y)) / kDeg; }
}  // namespace

std::vector<double> CalcFirstHitTimes(const EqualAreaSphereGrid& grid, const std::vector<DirectionSample>& dirs) {
  std::vector<double> first(static_cast<size_t>(grid.num_cells()), std::numeric_limits<double>::infinity());
  for (const DirectionSample& d : dirs) {
    double& f = first[static_cast<size_t>(grid.CellOf(Eigen::Vector3d(d.x, d.y, d.z)))];
    f = std::min(f, static_cast<double>(d.t));
  }
  return first;
}

double CalcCoverageAt(const std::vector<double>& first_hit_times, double t) {
  std::size_t n = 0;
  for (double f : first_hit_times) n += f < t;
  return first_hit_times.empty() ? 0.0 : static_cast<double>(n) / static_cast<double>(first_hit_times.size());
}

double CalcVerticalFovPerDirection(const std::vector<DirectionSample>& dirs, double window_s, double azimuth_bin_deg,
                                   std::vector<double>* extent_by_bin_deg) {
  if (!(azimuth_bin_deg > 0.0 && azimuth_bin_deg <= 360.0)) {
    throw std::invalid_argument("CalcVerticalFovPerDirection: azimuth_bin_deg must be in (0, 360]");
  }
  const int bins = std::max(1, static_cast<int>(std::lround(360.0 / azimuth_bin_deg)));
  std::vector<double> lo(static_cast<size_t>(bins), 90.0), hi(static_cast<size_t>(bins), -90.0);
  for (const DirectionSample& d : dirs) {
    if (!(d.t < window_s)) continue;
    double az = std::atan2(d.y, d.x) / kDeg;
    if (az < 0) az += 360.0;
    const size_t b = static_cast<size_t>(std::min(bins - 1, static_cast<int>(az / (360.0 / bins))));
    const double el = ElevationDeg(d.x, d.y, d.z);
    lo[b] = std::min(lo[b], el);
    hi[b] = std::max(hi[b], el);
  }
  double sum = 0.0;
  if (extent_by_bin_deg != nullptr) extent_by_bin_deg->clear();
  for (size_t b = 0; b < static_cast<size_t>(bins); ++b) {
    const double extent = hi[b] >= lo[b] ? hi[b] - lo[b] : 0.0;
    if (extent_by_bin_deg != nullptr) extent_by_bin_deg->push_back(extent);
    sum += extent;
  }
  return sum / bins;
}

DutyCycle CalcDutyCycle(const systems::Lidar& lidar, const std::vector<Eigen::Matrix3d>& R_WS, double elevation_step_deg,
                        double azimuth_step_deg) {
  if (R_WS.empty() || !(elevation_step_deg > 0.0) || !(azimuth_step_deg > 0.0)) {
    throw std::invalid_argument("CalcDutyCycle: needs sample orientations and positive steps");
  }
  DutyCycle out;
  const int n_az = std::max(1, static_cast<int>(std::lround(360.0 / azimuth_step_deg)));
  const int n_el = static_cast<int>(std::lround(180.0 / elevation_step_deg));
  for (int i = 0; i <= n_el; ++i) {
    const double e = -90.0 + 180.0 * i / n_el;
    double mean = 0.0, worst = 1.0, best = 0.0;
    for (int k = 0; k < n_az; ++k) {
      const double a = 360.0 * k / n_az;
      const Eigen::Vector3d d(std::cos(e * kDeg) * std::cos(a * kDeg), std::cos(e * kDeg) * std::sin(a * kDeg),
                              std::sin(e * kDeg));
      int inside = 0;
      for (const Eigen::Matrix3d& R : R_WS) inside += lidar.InFieldOfView(R.transpose() * d);
      const double f = static_cast<double>(inside) / static_cast<double>(R_WS.size());
      mean += f / n_az;
      worst = std::min(worst, f);
      best = std::max(best, f);
    }
    out.elevation_deg.push_back(e);
    out.mean.push_back(mean);
    out.worst.push_back(worst);
    out.best.push_back(best);
  }
  return out;
}

double CalcAnalyticStaticVerticalFov(double tilt_deg, double e_lo_deg, double e_hi_deg) {
  const int n = 36000;
  const double t = tilt_deg * kDeg;
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * kPi * (i + 0.5) / n;
    const double M = std::sqrt(std::cos(t) * std::cos(t) + std::sin(t) * std::sin(t) * std::cos(a) * std::cos(a));
    sum += std::asin(std::clamp(std::sin(e_hi_deg * kDeg) / M, -1.0, 1.0)) -
           std::asin(std::clamp(std::sin(e_lo_deg * kDeg) / M, -1.0, 1.0));
  }
  return sum / n / kDeg;
}

}  // namespace spinner::examples
