# tests/systems/sensors: the simulated sensors, one binary (one link instead of five).
spinner_test(NAME sensors_test
  SOURCES lidar_test.cc lidar_self_returns_test.cc imu_test.cc imu_errors_test.cc rpm_sensor_test.cc state_sensor_test.cc noise_test.cc
          despun_platform_test.cc
  DEPS spinner_systems_sensors spinner_simulator spinner_diagrams spinner_systems_primitives spinner_vehicle)
