#include "spinner/systems/estimators/voxel_downsample.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace spinner::systems::estimators {
namespace {

constexpr int kBits = 21;
constexpr std::int64_t kOffset = std::int64_t{1} << (kBits - 1);

std::uint64_t Key(std::int64_t i, std::int64_t j, std::int64_t k) {
  const auto u = [](std::int64_t v) { return static_cast<std::uint64_t>(v + kOffset) & ((1ull << kBits) - 1); };
  return (u(i) << (2 * kBits)) | (u(j) << kBits) | u(k);
}

}  // namespace

VoxelDownsampler::VoxelDownsampler(double leaf_size_m, double min_range_m, double max_range_m)
    : leaf_(leaf_size_m), min_range_(min_range_m), max_range_(max_range_m) {
  const auto fail = [](const char* name, double v, const char* what) {
    std::ostringstream os;
    os << "VoxelDownsampler: parameter " << name << " " << what << ", got " << v;
    throw std::invalid_argument(os.str());
  };
  if (!(std::isfinite(leaf_size_m) && leaf_size_m > 0.0)) fail("leaf_size_m", leaf_size_m, "must be positive");
  if (!(std::isfinite(min_range_m) && min_range_m >= 0.0)) fail("min_range_m", min_range_m, "must be >= 0");
  if (!(std::isfinite(max_range_m) && max_range_m > min_range_m)) {
    fail("max_range_m", max_range_m, "must be finite and above min_range_m");
  }
  if (max_range_m / leaf_size_m >= static_cast<double>(kOffset)) {
    fail("max_range_m / leaf_size_m", max_range_m / leaf_size_m, "must be below 2^20");
  }
}

void VoxelDownsampler::Downsample(const PointCloud& cloud, std::vector<Eigen::Vector3f>* out) {
  out->clear();
  keys_.clear();
  const double min2 = min_range_ * min_range_, max2 = max_range_ * max_range_;
  const double inv = 1.0 / leaf_;
  for (int i = 0; i < cloud.size(); ++i) {
    const LidarPoint& p = cloud.points[static_cast<size_t>(i)];
    const double r2 = double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z;
    if (!(r2 >= min2 && r2 <= max2)) continue;  // also drops NaN
    keys_.emplace_back(Key(static_cast<std::int64_t>(std::floor(p.x * inv)),
                           static_cast<std::int64_t>(std::floor(p.y * inv)),
                           static_cast<std::int64_t>(std::floor(p.z * inv))),
                       i);
  }
  std::sort(keys_.begin(), keys_.end());
  for (size_t a = 0; a < keys_.size();) {
    size_t b = a;
    int best = -1;
    double best_d2 = 0.0;
    for (; b < keys_.size() && keys_[b].first == keys_[a].first; ++b) {
      const LidarPoint& p = cloud.points[static_cast<size_t>(keys_[b].second)];
      const auto c = [&](float v) { return (std::floor(v * inv) + 0.5) * leaf_; };
      const double dx = p.x - c(p.x), dy = p.y - c(p.y), dz = p.z - c(p.z);
      const double d2 = dx * dx + dy * dy + dz * dz;
      if (best < 0 || d2 < best_d2) best = keys_[b].second, best_d2 = d2;
    }
    const LidarPoint& p = cloud.points[static_cast<size_t>(best)];
    out->emplace_back(p.x, p.y, p.z);
    a = b;
  }
}

}  // namespace spinner::systems::estimators
