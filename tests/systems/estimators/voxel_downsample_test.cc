#include "spinner/systems/estimators/voxel_downsample.h"

#include <cmath>
#include <algorithm>
#include <map>
#include <random>
#include <tuple>
#include <vector>

#include <gtest/gtest.h>

#include "tests/test_utilities/allocation_counter.h"
#include "tests/test_utilities/expect_message.h"

namespace spinner::systems::estimators {
namespace {

PointCloud RandomCloud(int n, double extent, std::uint32_t seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(static_cast<float>(-extent), static_cast<float>(extent));
  PointCloud c;
  for (int i = 0; i < n; ++i) {
    LidarPoint p;
    p.x = u(rng), p.y = u(rng), p.z = u(rng);
    c.points.push_back(p);
  }
  return c;
}

TEST(VoxelDownsampleTest, KeepsThePointNearestEachOccupiedCubesCentreWithinTheRangeGate) {
  const double leaf = 0.5, rmin = 0.5, rmax = 4.0;
  const PointCloud cloud = RandomCloud(20000, 5.0, 3);
  // Brute force: per cube, the point nearest its centre, among the gated points.
  std::map<std::tuple<long, long, long>, std::pair<double, Eigen::Vector3f>> best;
  for (const LidarPoint& p : cloud.points) {
    const double r = std::sqrt(double(p.x) * p.x + double(p.y) * p.y + double(p.z) * p.z);
    if (r < rmin || r > rmax) continue;
    const auto cell = [&](float v) { return static_cast<long>(std::floor(v / leaf)); };
    const std::tuple<long, long, long> key{cell(p.x), cell(p.y), cell(p.z)};
    const Eigen::Vector3d c((std::get<0>(key) + 0.5) * leaf, (std::get<1>(key) + 0.5) * leaf,
                            (std::get<2>(key) + 0.5) * leaf);
    const double d2 = (Eigen::Vector3d(p.x, p.y, p.z) - c).squaredNorm();
    auto it = best.find(key);
    if (it == best.end() || d2 < it->second.first) best[key] = {d2, Eigen::Vector3f(p.x, p.y, p.z)};
  }
  VoxelDownsampler ds(leaf, rmin, rmax);
  std::vector<Eigen::Vector3f> out;
  ds.Downsample(cloud, &out);
  ASSERT_EQ(out.size(), best.size());
  std::vector<Eigen::Vector3f> expected;
  for (const auto& [key, v] : best) expected.push_back(v.second);
  auto less = [](const Eigen::Vector3f& a, const Eigen::Vector3f& b) {
    return std::tie(a.x(), a.y(), a.z()) < std::tie(b.x(), b.y(), b.z());
  };
  std::sort(out.begin(), out.end(), less);
  std::sort(expected.begin(), expected.end(), less);
  for (size_t i = 0; i < out.size(); ++i) EXPECT_EQ(out[i], expected[i]) << i;
}

TEST(VoxelDownsampleTest, ReusesItsBuffersAfterTheFirstFrame) {
  const PointCloud cloud = RandomCloud(5000, 10.0, 5);
  VoxelDownsampler ds(0.3, 0.1, 40.0);
  std::vector<Eigen::Vector3f> out;
  ds.Downsample(cloud, &out);
  spinner::testing::CountAllocations count;
  ds.Downsample(cloud, &out);
  EXPECT_EQ(count.count(), 0);
}

TEST(VoxelDownsampleTest, RejectsBadParametersByName) {
  EXPECT_MESSAGE(VoxelDownsampler(0.0, 0.1, 40.0), "leaf_size_m");
  EXPECT_MESSAGE(VoxelDownsampler(0.3, -1.0, 40.0), "min_range_m");
  EXPECT_MESSAGE(VoxelDownsampler(0.3, 1.0, 0.5), "max_range_m");
  EXPECT_MESSAGE(VoxelDownsampler(1e-6, 0.0, 40.0), "2^20");
}

}  // namespace
}  // namespace spinner::systems::estimators
