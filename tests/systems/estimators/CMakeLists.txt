# tests/systems/estimators: LiDAR-inertial odometry, one binary.
# tests/test_utilities/allocation_counter.cc interposes malloc for the whole binary.
spinner_test(NAME estimators_test
  SOURCES ${PROJECT_SOURCE_DIR}/tests/test_utilities/allocation_counter.cc imu_propagation_test.cc deskew_test.cc
          voxel_map_test.cc plane_fit_test.cc voxel_downsample_test.cc lidar_inertial_odometry_test.cc
          platform_to_body_test.cc
  DEPS spinner_systems_estimators spinner_systems_sensors spinner_systems_primitives spinner_simulator spinner_diagrams
       spinner_systems_primitives spinner_vehicle)
