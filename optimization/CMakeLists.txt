# optimization/: a sparse NLP interface over Ipopt and the shooting OCPs on it; MINCO
# minimum-jerk and minimum-snap trajectories with their time allocation.
spinner_library(NAME spinner_optimization
  SOURCES nlp.cc multiple_shooting.cc minco.cc time_allocation.cc
  DEPS Eigen3::Eigen PRIVATE_DEPS spinner_deps_ipopt)
