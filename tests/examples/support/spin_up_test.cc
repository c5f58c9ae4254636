#include "examples/support/spin_up.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace spinner::examples {
namespace {

// Lift-off at 1 s, then r(t) = 9 (1 - exp(-(t - 1) / 2)): 90 % of it at t - 1 = 2 ln 10.
TEST(SpinUpTest, FirstOrderSpinUpAfterLiftOff) {
  std::vector<double> t, r, z;
  for (int k = 0; k <= 3000; ++k) {
    t.push_back(0.01 * k);
    z.push_back(t.back() < 1.0 ? 0.09 : 0.09 + (t.back() - 1.0));
    r.push_back(t.back() < 1.0 ? 0.0 : 9.0 * (1.0 - std::exp(-(t.back() - 1.0) / 2.0)));
  }
  const SpinUp s = CalcSpinUp(t, r, z, 30.0, 5.0, 0.9, 0.095);
  EXPECT_NEAR(s.steady_rad_s, 9.0, 1e-3);  // the tail is within 9 exp(-12) of 9
  EXPECT_LT(s.steady_std, 1e-3);
  EXPECT_NEAR(s.takeoff_s, 1.01, 1e-9);
  EXPECT_NEAR(s.spin_up_s, 2.0 * std::log(10.0), 0.02);
}

TEST(SpinUpTest, NoLiftOffIsNaN) {
  const SpinUp s = CalcSpinUp({0.0, 1.0}, {1.0, 1.0}, {0.0, 0.0}, 1.0, 1.0, 0.9, 0.1);
  EXPECT_TRUE(std::isnan(s.takeoff_s));
  EXPECT_TRUE(std::isnan(s.spin_up_s));
  EXPECT_THROW(CalcSpinUp({0.0}, {1.0}, {}, 1.0, 1.0, 0.9, 0.1), std::invalid_argument);
}

}  // namespace
}  // namespace spinner::examples
