# tests/systems/planning: trajectories, flatness, the source block, and the receding-horizon
# planner (search, back end, splicing, the planner and mission blocks), one binary.
# tests/test_utilities/allocation_counter.cc interposes malloc for the whole binary: a test here
# that counts allocations includes its header.
spinner_test(NAME planning_test
  SOURCES ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc lemniscate_test.cc flatness_test.cc trajectory_source_test.cc
          minco_trajectory_test.cc spliced_trajectory_test.cc path_search_test.cc local_trajectory_test.cc
          local_planner_test.cc
  DEPS spinner_systems_planning spinner_vehicle spinner_simulator)
