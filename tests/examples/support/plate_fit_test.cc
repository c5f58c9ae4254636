#include "examples/support/plate_fit.h"

#include <gtest/gtest.h>

#include <vector>

namespace spinner::examples {
namespace {

// Rates made by the model itself at known coefficients: the fit must find them again and say
// that it converged, after an honest number of iterations.
TEST(PlateFitTest, RecoversTheCoefficientsThatMadeTheRates) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const double drag = 0.8, swirl = 3.5;
  const std::vector<double> widths{20.0, 30.0, 40.0};
  std::vector<double> rates;
  for (double w : widths) rates.push_back(QuasiStaticRate(vehicle, w, drag, swirl));
  EXPECT_GT(rates[0], rates[1]);  // narrower plates spin faster
  EXPECT_GT(rates[1], rates[2]);
  const PlateFit fit = FitPlates(vehicle, widths, rates, 0.6, 4.5);
  EXPECT_TRUE(fit.converged) << fit.stop_reason;
  EXPECT_GT(fit.iterations, 0);
  EXPECT_LT(fit.iterations, 60);
  EXPECT_NEAR(fit.drag, drag, 1e-4 * drag);
  EXPECT_NEAR(fit.swirl, swirl, 1e-4 * swirl);
  ASSERT_EQ(fit.model_rad_s.size(), 3u);
  for (size_t i = 0; i < 3; ++i) EXPECT_NEAR(fit.model_rad_s[i], rates[i], 1e-6 * rates[i]);
}

TEST(PlateFitTest, StartingAtTheAnswerStopsAtOnce) {
  const physics::SpinnerParams vehicle = physics::DefaultSpinnerParams();
  const std::vector<double> widths{20.0, 40.0};
  std::vector<double> rates;
  for (double w : widths) rates.push_back(QuasiStaticRate(vehicle, w, 0.7, 3.9));
  const PlateFit fit = FitPlates(vehicle, widths, rates, 0.7, 3.9);
  EXPECT_TRUE(fit.converged);
  EXPECT_EQ(fit.iterations, 0);
  EXPECT_EQ(fit.stop_reason, "squared residual below 1e-20");
}

}  // namespace
}  // namespace spinner::examples
