// EqualAreaSphereGrid: exactly N cells of equal area, found consistently.
#include "examples/support/sphere_grid.h"

#include <cmath>
#include <random>
#include <vector>

#include <gtest/gtest.h>

namespace spinner::examples {
namespace {

constexpr double kPi = 3.14159265358979323846;

TEST(SphereGridTest, CellsHaveEqualAreaAndCoverTheSphere) {
  for (int n : {3, 12, 100, 10000}) {
    const EqualAreaSphereGrid grid(n);
    int total = 2;
    for (int m : grid.cells_per_collar()) total += m;
    EXPECT_EQ(total, n);
    // Each collar's area (2 pi dz) is a whole number of cells.
    const auto& z = grid.boundaries_z();
    EXPECT_NEAR(2 * kPi * (1 - z.front()), grid.cell_area_sr(), 1e-12);
    for (int i = 0; i < grid.num_collars(); ++i) {
      EXPECT_NEAR(2 * kPi * (z[static_cast<size_t>(i)] - z[static_cast<size_t>(i) + 1]) / grid.cell_area_sr(),
                  grid.cells_per_collar()[static_cast<size_t>(i)], 1e-9);
    }
    EXPECT_NEAR(z.back(), -1.0 + 2.0 / n, 1e-12);
  }
  // Uniform random directions fill the cells evenly (Poisson spread).
  const EqualAreaSphereGrid grid(10000);
  std::mt19937_64 gen(3);
  std::normal_distribution<double> g;
  std::vector<int> counts(10000, 0);
  const int draws = 1000000;
  for (int i = 0; i < draws; ++i) {
    const int c = grid.CellOf(Eigen::Vector3d(g(gen), g(gen), g(gen)));
    ASSERT_GE(c, 0);
    ASSERT_LT(c, 10000);
    ++counts[static_cast<size_t>(c)];
  }
  double chi2 = 0;
  for (int c : counts) chi2 += (c - 100.0) * (c - 100.0) / 100.0;
  EXPECT_NEAR(chi2 / 9999, 1.0, 0.06);
  EXPECT_EQ(grid.CellOf(Eigen::Vector3d::UnitZ()), 0);
  EXPECT_EQ(grid.CellOf(-Eigen::Vector3d::UnitZ()), 9999);
  // About square: ~sqrt(pi N / 4) collars.
  EXPECT_NEAR(grid.num_collars(), std::sqrt(kPi * 10000 / 4), 5);
}

}  // namespace
}  // namespace spinner::examples
