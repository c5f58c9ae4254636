# tests/optimization
spinner_test(NAME optimization_test SOURCES nlp_test.cc multiple_shooting_test.cc
  least_squares_shooting_test.cc DEPS spinner_optimization spinner_systems_controllers spinner_vehicle)
# MINCO and its time allocation; the allocation-free check is its own binary
# because it interposes malloc.
spinner_test(NAME minco_test SOURCES minco_test.cc time_allocation_test.cc DEPS spinner_optimization)
spinner_test(NAME minco_limit_malloc_test
  SOURCES minco_limit_malloc_test.cc ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc
  DEPS spinner_optimization)
