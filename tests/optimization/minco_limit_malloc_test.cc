// Minco::Generate, Eval, EvalSample, Cost and coefficients allocate nothing once Reset has
// sized the object (minco.h). Counts heap allocations by interposing malloc, calloc and
// realloc (tests/test_utilities/allocation_counter.h); hence its own binary.
#include <cmath>
#include <cstddef>

#include <gtest/gtest.h>

#include "spinner/optimization/minco.h"
#include "tests/test_utilities/allocation_counter.h"

namespace spinner::optimization {
namespace {

TEST(MincoLimitMallocTest, RepeatedSolvesDoNotAllocate) {
  for (int s : {3, 4}) {
    const int m = 50;
    Minco minco(s, m);
    Eigen::Matrix3Xd head = Eigen::Matrix3Xd::Zero(3, s), tail = Eigen::Matrix3Xd::Zero(3, s);
    tail(0, 0) = 10.0;
    Eigen::Matrix3Xd waypoints = Eigen::Matrix3Xd::Random(3, m - 1);
    Eigen::VectorXd durations = Eigen::VectorXd::Constant(m, 0.8);
    minco.Generate(head, tail, waypoints, durations);  // warm-up
    double sink = 0.0;
    long allocations = 0;
    {
      ::spinner::testing::CountAllocations counter;
      for (int rep = 0; rep < 20; ++rep) {
        durations[rep % m] += 0.01;
        waypoints(1, rep % (m - 1)) += 0.1;
        minco.Generate(head, tail, waypoints, durations);
        sink += minco.Eval(0.37 * rep, 1).norm() + minco.EvalSample(1.3).snap.norm() + minco.Cost();
        sink += minco.coefficients(rep % m)(0, 3);
      }
      allocations = counter.count();
    }
    EXPECT_EQ(allocations, 0) << "s = " << s;
    // The counter sees Eigen's heap: a dynamic temporary is counted.
    Eigen::Matrix3Xd copy;
    {
      ::spinner::testing::CountAllocations counter;
      copy = minco.coefficients(0);
      allocations = counter.count();
    }
    EXPECT_GE(allocations, 1);
    sink += copy(0, 0);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
}  // namespace spinner::optimization
