# systems/sensors: the simulated sensors (issue 5) -- Lidar (Embree, through
# physics::Scene), Imu, RpmSensor -- and the kinematic source that drives them alone.
spinner_library(NAME spinner_systems_sensors
  SOURCES noise.cc worker_pool.cc prescribed_spin.cc lidar.cc imu.cc rpm_sensor.cc state_sensor.cc sphere_grid.cc
          fov_metrics.cc
  DEPS spinner_systems_framework spinner_physics)
target_link_libraries(spinner_systems_sensors PRIVATE Threads::Threads)
