# systems/mapping: the onboard occupancy map -- the voxel traversal (3D DDA), the rolling-window
# log-odds grid with inflation and distance queries, and OnboardMap, the block that builds it
# from the LIO's registered frames.
spinner_library(NAME spinner_systems_mapping
  SOURCES occupancy_map.cc onboard_map.cc
  DEPS Eigen3::Eigen spinner_systems_framework spinner_systems_estimators)
