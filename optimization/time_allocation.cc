#include "spinner/optimization/time_allocation.h"

#include <cmath>
#include <cstdio>
#include <stdexcept>
#include <string>

namespace spinner::optimization {
namespace {

std::string Num(double v) {
  if (std::isnan(v)) return "nan";
  char buffer[32];
  std::snprintf(buffer, sizeof(buffer), "%.6g", v);
  return buffer;
}

void RequirePositive(const char* who, const char* field, double value) {
  if (!(value > 0.0) || !std::isfinite(value))
    throw std::invalid_argument(std::string(who) + ": " + field + " is " + Num(value) +
                                "; it must be finite and > 0");
}

}  // namespace

void TrapezoidalTimeAllocationOptions::Validate() const {
  const char* who = "TrapezoidalTimeAllocationOptions";
  RequirePositive(who, "max_velocity_m_s", max_velocity_m_s);
  RequirePositive(who, "max_acceleration_m_s2", max_acceleration_m_s2);
  RequirePositive(who, "time_scale", time_scale);
}

double TrapezoidalDuration(double length_m, double max_velocity_m_s,
                           double max_acceleration_m_s2) {
  const char* who = "TrapezoidalDuration";
  RequirePositive(who, "max_velocity_m_s", max_velocity_m_s);
  RequirePositive(who, "max_acceleration_m_s2", max_acceleration_m_s2);
  if (!(length_m >= 0.0) || !std::isfinite(length_m))
    throw std::invalid_argument(std::string(who) + ": length_m is " + Num(length_m) +
                                "; it must be finite and >= 0");
  const double v = max_velocity_m_s, a = max_acceleration_m_s2;
  if (length_m >= v * v / a) return length_m / v + v / a;  // trapezoid
  return 2.0 * std::sqrt(length_m / a);                    // triangle
}

Eigen::VectorXd TrapezoidalTimeAllocation(const Eigen::Ref<const Eigen::Matrix3Xd>& waypoints,
                                          const TrapezoidalTimeAllocationOptions& options) {
  options.Validate();
  const Eigen::Index n = waypoints.cols();
  if (n < 2)
    throw std::invalid_argument("TrapezoidalTimeAllocation: waypoints has " + std::to_string(n) +
                                " columns; it must have >= 2 (start and end included)");
  for (Eigen::Index c = 0; c < n; ++c)
    if (!waypoints.col(c).allFinite())
      throw std::invalid_argument("TrapezoidalTimeAllocation: waypoint " + std::to_string(c) +
                                  " is not finite");
  Eigen::VectorXd durations(n - 1);
  for (Eigen::Index i = 0; i + 1 < n; ++i) {
    const double length = (waypoints.col(i + 1) - waypoints.col(i)).norm();
    if (!(length > 0.0))
      throw std::invalid_argument("TrapezoidalTimeAllocation: waypoints " + std::to_string(i) +
                                  " and " + std::to_string(i + 1) +
                                  " coincide; a piece needs a positive length");
    durations[i] = options.time_scale * TrapezoidalDuration(length, options.max_velocity_m_s,
                                                            options.max_acceleration_m_s2);
  }
  return durations;
}

}  // namespace spinner::optimization
