# The LIO against sensors as imperfect as real ones: the first 30 s of the garage mission (the
# south aisle at up to 0.8 m/s) on the vehicle's own LiDAR-inertial odometry, 50 draws of
# imperfections none of which the estimator is told.
# Each draw has its own noise seed:
#   airframe vibration at the rotor frequencies (1x imbalance and 3x blade pass of each rotor,
#   rotating in the rotor plane) on the Mid-360's IMU: up to 2 m/s^2 and 0.05 rad/s per rotor
#   and harmonic (assumed: an unisolated mount on a carbon frame);
#   gyro scale-factor error up to +/-0.5 % per axis (ICM-40609's sensitivity tolerance) and
#   g-sensitivity up to 0.1 deg/s/g (1.75e-4 rad/s per m/s^2; typical of MEMS gyros);
#   the IMU's biases at the datasheet bounds (+/-0.5 deg/s, +/-20 mg; a sign per axis);
#   a LiDAR-IMU time offset up to +/-5 ms;
#   an extrinsic calibration error of the Mid-360's housing up to 1 deg and 1 cm (uniform in
#   balls); and returns from the vehicle's own arms and rotor discs, always on.
# Goal (issue 14): p95 ATE <= 0.05 m, no divergence.
#   spinner-sweep configs/sweeps/lio_segment.yaml -j 2 --out out/sweep-lio-segment
study: spinner-navigate
set:
  mission.max_time_s: 30.0
  sensors.lidar.self_returns: true
draws:
  count: 50
  seed: 2027
  keys:
    sensors.lidar_imu.vibration.accel_m_s2: {uniform: [0.0, 2.0]}
    sensors.lidar_imu.vibration.gyro_rad_s: {uniform: [0.0, 0.05]}
    sensors.lidar_imu.gyro_scale_error: {uniform: [-0.005, 0.005], size: 3}
    sensors.lidar_imu.gyro_g_sensitivity_rad_s_per_m_s2: {uniform: [-1.75e-4, 1.75e-4], size: 3}
    sensors.lidar_imu.gyro_bias_rad_s: {choice: [-0.0087, 0.0087], size: 3}
    sensors.lidar_imu.accel_bias_m_s2: {choice: [-0.2, 0.2], size: 3}
    sensors.lidar_imu.time_offset_s: {uniform: [-0.005, 0.005]}
    sensors.lidar.extrinsic_error_rad: {ball: 0.01745, size: 3}
    sensors.lidar.extrinsic_error_m: {ball: 0.01, size: 3}
seeds: {from: 1, per_draw: true}
figures:
  ate_m: ate_rmse_m
  end_point_error_m: end_point_error_m
  max_tracking_error_m: max_tracking_error_m
  min_clearance_m: {path: min_clearance_m, worst: min}
  lio_p99_ms: lio_ms.p99
  nmpc_failures: nmpc_failures
  complete: {path: mission_complete, worst: min}
  lio_frames_skipped: lio_frames_skipped
