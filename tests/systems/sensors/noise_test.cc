// The counter-based random numbers and the inverse normal CDF.
#include "spinner/systems/sensors/noise.h"

#include <cmath>

#include <gtest/gtest.h>

namespace spinner::systems {
namespace {

TEST(NoiseTest, InverseNormalCdfMatchesKnownQuantiles) {
  // Phi^-1 at (p, z) pairs to 10 digits.
  const double table[][2] = {{0.5, 0.0},           {0.8413447460685429, 1.0}, {0.975, 1.959963984540054},
                             {0.001, -3.090232306167813}, {1e-9, -5.997807015007686}, {0.02, -2.053748910631823}};
  for (const auto& row : table) {
    EXPECT_NEAR(InverseNormalCdf(row[0]), row[1], 2e-9 * std::max(1.0, std::abs(row[1]))) << row[0];
    EXPECT_NEAR(InverseNormalCdf(1.0 - row[0]), -row[1], 2e-8 * std::max(1.0, std::abs(row[1]))) << row[0];
  }
}

TEST(NoiseTest, GaussiansHaveUnitVarianceAndStreamsAreIndependent) {
  const std::uint64_t a = StreamKey(1, 1), b = StreamKey(1, 2), c = StreamKey(2, 1);
  EXPECT_NE(a, b);
  EXPECT_NE(a, c);
  double sum = 0, sum2 = 0, cross = 0;
  const int n = 200000;
  for (int i = 0; i < n; ++i) {
    const double x = GaussianFromBits(RandomBits(a, static_cast<std::uint64_t>(i)));
    const double y = GaussianFromBits(RandomBits(b, static_cast<std::uint64_t>(i)));
    sum += x;
    sum2 += x * x;
    cross += x * y;
  }
  EXPECT_NEAR(sum / n, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(sum2 / n, 1.0, 5.0 * std::sqrt(2.0 / n));
  EXPECT_NEAR(cross / n, 0.0, 5.0 / std::sqrt(n));
  // A pure function of (key, counter).
  EXPECT_EQ(RandomBits(a, 12345), RandomBits(a, 12345));
  const double u = UniformFromBits(RandomBits(a, 7));
  EXPECT_GE(u, 0.0);
  EXPECT_LT(u, 1.0);
}

}  // namespace
}  // namespace spinner::systems
