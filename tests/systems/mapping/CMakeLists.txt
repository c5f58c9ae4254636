# tests/systems/mapping: the occupancy map and its voxel traversal, one binary.
# tests/test_utilities/allocation_counter.cc interposes malloc for the whole binary.
spinner_test(NAME mapping_test
  SOURCES ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc voxel_traversal_test.cc
          occupancy_map_test.cc
  DEPS spinner_systems_mapping)
