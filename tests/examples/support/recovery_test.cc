#include "examples/support/recovery.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace spinner::examples {
namespace {

// d(t) = 0 before a gust at 2 s, then a decaying bump 0.3 exp(-(t - 2)) sampled every 0.1 s.
struct Record {
  std::vector<double> t, d;
};
Record Bump(double end) {
  Record r;
  for (int k = 0; k * 0.1 <= end + 1e-12; ++k) {
    const double t = k * 0.1;
    r.t.push_back(t);
    r.d.push_back(t < 2.0 ? 0.0 : 0.3 * std::exp(-(t - 2.0)));
  }
  return r;
}

TEST(RecoveryTest, TheFirstSampleBelowTheThresholdForGood) {
  const Record r = Bump(10.0);
  // 0.3 exp(-(t - 2)) < 0.05 for t - 2 > ln 6 = 1.79: the last sample above is t = 3.7.
  const Recovery rec = CalcRecovery(r.t, r.d, 2.0, 0.05, 1.0, 0.1, 10.0, 2.0);
  EXPECT_TRUE(rec.recovered);
  EXPECT_NEAR(rec.recovery_s, 3.8 - 2.0, 1e-9);
  // The late mean: samples 8.0 .. 10.0, 21 of them.
  double late = 0;
  for (int k = 80; k <= 100; ++k) late += 0.3 * std::exp(-(k * 0.1 - 2.0));
  EXPECT_NEAR(rec.late_mean, late / 21, 1e-12);
}

TEST(RecoveryTest, NotRecoveredWhenTheHoldIsLongerThanWhatIsLeft) {
  const Record r = Bump(4.0);
  const Recovery rec = CalcRecovery(r.t, r.d, 2.0, 0.05, 1.0, 0.1, 4.0, 1.0);
  EXPECT_FALSE(rec.recovered);
  EXPECT_NEAR(rec.recovery_s, 4.0 - 2.0, 1e-9);
}

TEST(RecoveryTest, NeverAboveTheThresholdIsRecoveredAtOnce) {
  const Record r = Bump(10.0);
  const Recovery rec = CalcRecovery(r.t, r.d, 2.0, 0.5, 1.0, 0.1, 10.0, 2.0);
  EXPECT_TRUE(rec.recovered);
  EXPECT_EQ(rec.recovery_s, 0.0);
  EXPECT_THROW(CalcRecovery({}, {}, 0, 1, 1, 1, 1, 1), std::invalid_argument);
}

}  // namespace
}  // namespace spinner::examples
