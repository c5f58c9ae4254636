# systems/estimators: LiDAR-inertial odometry -- the IMU propagation of the
# error-state filter, the per-point de-skew, the frame downsampling, the map, the iterated
# update (LioFilter) and its block (LidarInertialOdometry); PlatformToBody, the estimate of a
# de-spun sensor platform turned into the body's.
spinner_library(NAME spinner_systems_estimators
  SOURCES imu_propagation.cc deskew.cc voxel_downsample.cc voxel_map.cc plane_fit.cc lio_filter.cc
          lidar_inertial_odometry.cc platform_to_body.cc
  DEPS spinner_systems_sensors spinner_systems_framework spinner_vehicle Eigen3::Eigen)
