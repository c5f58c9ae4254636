# systems/sensors: the simulated sensors -- Lidar (Embree, through physics::Scene), Imu,
# RpmSensor, StateSensor -- their noise models, and the de-spun platform a LiDAR may sit on.
spinner_library(NAME spinner_systems_sensors
  SOURCES noise.cc lidar.cc lidar_pattern.cc lidar_self_returns.cc imu.cc rpm_sensor.cc state_sensor.cc
          despun_platform.cc
  DEPS spinner_systems_framework spinner_physics spinner_common spinner_vehicle)
