# systems/planning: trajectories (hover, the paper's lemniscate, MINCO), differential
# flatness to full references, and the source block that feeds the NMPC.
spinner_library(NAME spinner_systems_planning
  SOURCES hover_trajectory.cc lemniscate.cc flatness.cc trajectory_source.cc minco_trajectory.cc
  DEPS spinner_systems_framework spinner_optimization spinner_vehicle Eigen3::Eigen)
