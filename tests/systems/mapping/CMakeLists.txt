# tests/systems/mapping: the occupancy map and its voxel traversal, one binary.
spinner_test(NAME mapping_test
  SOURCES voxel_traversal_test.cc occupancy_map_test.cc
  DEPS spinner_systems_mapping)
