#pragma once
/// @file
/// CountAllocations: counts the heap allocations made while it lives, for "allocates
/// nothing" checks. allocation_counter.cc interposes malloc, calloc and realloc for the
/// whole test binary that lists it among its sources (Eigen allocates with malloc, operator
/// new calls malloc); every test of such a binary includes this header.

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
