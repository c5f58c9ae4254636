#pragma once
/// @file
/// CountAllocations: counts the heap allocations made while it lives, for the planning
/// tests' "Calc allocates nothing" checks. allocation_counter.cc interposes malloc, calloc
/// and realloc for the whole planning_test binary (Eigen allocates with malloc, operator
/// new calls malloc), as tests/systems/primitives/allocation_test.cc does; another test in
/// this binary that needs a counter includes this header rather than interposing again.

namespace spinner::testing {

class CountAllocations {
 public:
  CountAllocations();
  ~CountAllocations();
  CountAllocations(const CountAllocations&) = delete;
  CountAllocations& operator=(const CountAllocations&) = delete;
  long count() const;
};

}  // namespace spinner::testing
