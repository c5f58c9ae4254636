# systems/planning: trajectories (hover, the paper's lemniscate, MINCO, spliced), differential
# flatness to full references, the source block that feeds the NMPC, and the receding-horizon
# planner on the onboard map (A* front end, MINCO back end, the planner and mission blocks).
spinner_library(NAME spinner_systems_planning
  SOURCES hover_trajectory.cc lemniscate.cc flatness.cc trajectory_source.cc minco_trajectory.cc
          spliced_trajectory.cc path_search.cc local_trajectory.cc local_planner.cc waypoint_mission.cc
  DEPS spinner_systems_framework spinner_optimization spinner_vehicle spinner_systems_mapping Eigen3::Eigen)
