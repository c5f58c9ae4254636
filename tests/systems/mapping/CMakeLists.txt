# tests/systems/mapping: the occupancy map and its voxel traversal, one binary.
# tests/test_utilities/allocation_counter.cc interposes malloc for the whole binary.
spinner_test(NAME mapping_test
  SOURCES ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc voxel_traversal_test.cc
          occupancy_map_test.cc
  DEPS spinner_systems_mapping)
# OnboardMap in the loop with the simulated Mid-360 and the LIO.
spinner_test(NAME mapping_onboard_map_test SOURCES onboard_map_test.cc
  DEPS spinner_systems_mapping spinner_systems_estimators spinner_systems_sensors spinner_systems_primitives
       spinner_simulator spinner_diagrams spinner_physics spinner_vehicle)
