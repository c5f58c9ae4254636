# tests/systems/primitives: one binary for all primitives (one link instead of one per block).
spinner_test(NAME primitives_test
  SOURCES constant_test.cc gain_test.cc adder_test.cc integrator_block_test.cc
          pass_through_test.cc zero_order_hold_test.cc saturation_test.cc mux_test.cc
          demux_test.cc vector_log_test.cc
  DEPS spinner_systems_primitives spinner_simulator spinner_diagrams GTest::gmock)
# Interposes malloc to count allocations, so it is a binary of its own.
spinner_test(NAME primitives_allocation_test
  SOURCES allocation_test.cc ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc
  DEPS spinner_systems_primitives spinner_simulator spinner_diagrams)
