# systems/estimators: LiDAR-inertial odometry (issue 7) -- so far the IMU propagation of the
# error-state filter and the per-point de-skew of a LiDAR frame.
spinner_library(NAME spinner_systems_estimators
  SOURCES imu_propagation.cc deskew.cc
  DEPS spinner_systems_sensors spinner_systems_framework Eigen3::Eigen)
