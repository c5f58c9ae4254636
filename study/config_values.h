#pragma once
/// @file
/// Checked reads of config values that every study needs: a positive number, a vector of a
/// fixed size. Each throws ConfigError naming the key (exit status 2 in a study).

#include <string>
#include <vector>

#include <Eigen/Core>

#include "spinner/study/config.h"

namespace spinner::study {

/// The number at `key`; must be > 0.
inline double Positive(const Config& c, const std::string& key) {
  const double v = c.GetDouble(key);
  if (!(v > 0.0)) c.ThrowInvalid(key, "must be positive");
  return v;
}

/// The list at `key`; must hold three numbers.
inline Eigen::Vector3d Vector3(const Config& c, const std::string& key) {
  const std::vector<double> v = c.GetDoubles(key);
  if (v.size() != 3) c.ThrowInvalid(key, "needs three numbers");
  return Eigen::Vector3d(v[0], v[1], v[2]);
}

}  // namespace spinner::study
