// Minco::Generate, Eval, EvalSample, Cost and coefficients allocate nothing once Reset has
// sized the object (minco.h). Counts heap allocations by interposing malloc, calloc and
// realloc (Eigen allocates with malloc; operator new calls malloc), as
// tests/systems/planning/allocation_counter.cc does; hence its own binary.
#include <atomic>
#include <cmath>
#include <cstddef>

#include <gtest/gtest.h>

#include "optimization/minco.h"

extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t n, std::size_t size);
void* __libc_realloc(void* p, std::size_t size);
void __libc_free(void* p);
}

namespace {
std::atomic<bool> g_counting{false};
std::atomic<long> g_allocations{0};
void Count() {
  if (g_counting.load(std::memory_order_relaxed)) g_allocations.fetch_add(1);
}
}  // namespace

extern "C" {
void* malloc(std::size_t size) {
  Count();
  return __libc_malloc(size);
}
void* calloc(std::size_t n, std::size_t size) {
  Count();
  return __libc_calloc(n, size);
}
void* realloc(void* p, std::size_t size) {
  Count();
  return __libc_realloc(p, size);
}
void free(void* p) { __libc_free(p); }
}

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
    g_allocations = 0;
    g_counting = true;
    for (int rep = 0; rep < 20; ++rep) {
      durations[rep % m] += 0.01;
      waypoints(1, rep % (m - 1)) += 0.1;
      minco.Generate(head, tail, waypoints, durations);
      sink += minco.Eval(0.37 * rep, 1).norm() + minco.EvalSample(1.3).snap.norm() + minco.Cost();
      sink += minco.coefficients(rep % m)(0, 3);
    }
    g_counting = false;
    EXPECT_EQ(g_allocations.load(), 0) << "s = " << s;
    // The counter sees Eigen's heap: a dynamic temporary is counted.
    g_allocations = 0;
    g_counting = true;
    const Eigen::Matrix3Xd copy = minco.coefficients(0);
    g_counting = false;
    EXPECT_GE(g_allocations.load(), 1);
    sink += copy(0, 0);
    EXPECT_TRUE(std::isfinite(sink));
  }
}

}  // namespace
}  // namespace spinner::optimization
