#include "spinner/study/statistics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include <nlohmann/json.hpp>

#include "spinner/study/results.h"

namespace spinner::study {
namespace {

TEST(StatisticsTest, PercentileInterpolatesLikeNumpy) {
  // numpy.percentile([4, 1, 3, 2], [0, 50, 99, 100]) = 1, 2.5, 3.97, 4
  const std::vector<double> v{4, 1, 3, 2};
  EXPECT_DOUBLE_EQ(Percentile(v, 0.0), 1.0);
  EXPECT_DOUBLE_EQ(Percentile(v, 0.5), 2.5);
  EXPECT_NEAR(Percentile(v, 0.99), 3.97, 1e-12);
  EXPECT_DOUBLE_EQ(Percentile(v, 1.0), 4.0);
  EXPECT_DOUBLE_EQ(Percentile({7.0}, 0.3), 7.0);
  EXPECT_TRUE(std::isnan(Percentile({}, 0.5)));
  EXPECT_THROW(Percentile(v, 1.5), std::invalid_argument);
  EXPECT_THROW(Percentile(v, NAN), std::invalid_argument);
}

TEST(StatisticsTest, SolveTimeStatsCountTheSolvesOverBudget) {
  Results r;
  SetSolveTimeStats(&r, "nmpc", {1.0, 2.0, 12.0, 3.0, 10.5}, 10.0);
  const auto& j = r.json();
  EXPECT_DOUBLE_EQ(j.at("nmpc_solve_ms").at("median").get<double>(), 3.0);
  EXPECT_DOUBLE_EQ(j.at("nmpc_solve_ms").at("max").get<double>(), 12.0);
  EXPECT_DOUBLE_EQ(j.at("nmpc_solve_ms").at("solves").get<double>(), 5.0);
  EXPECT_DOUBLE_EQ(j.at("nmpc_over_budget").get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j.at("nmpc_budget_ms").get<double>(), 10.0);
  // The real-time figure: solves longer than one control period.
  EXPECT_DOUBLE_EQ(j.at("nmpc_over_period").get<double>(), 2.0);
  EXPECT_DOUBLE_EQ(j.at("nmpc_period_ms").get<double>(), 10.0);
}

TEST(StatisticsTest, NoSolvesGiveNoSolveTimes) {
  Results r;
  SetSolveTimeStats(&r, "nmpc", {}, 10.0);
  EXPECT_TRUE(r.json().at("nmpc_solve_ms").at("median").is_null());
  EXPECT_DOUBLE_EQ(r.json().at("nmpc_solve_ms").at("solves").get<double>(), 0.0);
  EXPECT_DOUBLE_EQ(r.json().at("nmpc_over_period").get<double>(), 0.0);
}

}  // namespace
}  // namespace spinner::examples
