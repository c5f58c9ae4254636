# systems/mapping: the onboard occupancy map -- the voxel traversal (3D DDA) and the
# rolling-window log-odds grid with inflation and distance queries.
spinner_library(NAME spinner_systems_mapping
  SOURCES occupancy_map.cc
  DEPS Eigen3::Eigen)
