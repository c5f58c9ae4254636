# The gust study (4.8 m/s fan jet on a 1.0 m hover, paper Sec. V) with the controller's model
# wrong as in robustness_track.yaml: 50 draws, each with its own noise seed; the gusted flight
# only (study.still_air: false). Goal (issue 14): p95 max deviation < 0.31 m (the paper's).
#   spinner-sweep configs/sweeps/robustness_gust.yaml -j 2 --out out/sweep-robustness-gust
study: spinner-gust
set:
  study.still_air: false
draws:
  count: 50
  seed: 2026
  keys:
    controller.model_error.mass: {uniform: [0.85, 1.15]}
    controller.model_error.inertia: {uniform: [0.8, 1.2]}
    controller.model_error.thrust_coeff: {uniform: [0.9, 1.1]}
    controller.model_error.torque_coeff: {uniform: [0.8, 1.2]}
    controller.model_error.com_offset_m: {ball: 0.01, size: 3}
    spinner.motors.time_constant_s: {log_uniform: [0.015, 0.06]}
    sensors.imu.gyro_bias_rad_s: {choice: [-0.0087, 0.0087], size: 3}
    sensors.imu.accel_bias_m_s2: {choice: [-0.2, 0.2], size: 3}
seeds: {from: 1, per_draw: true}
figures:
  max_deviation_m: max_deviation_m
  mean_deviation_m: mean_deviation_m
  recovery_time_s: recovery_time_s      # the run's length (20 s) when not recovered
  late_mean_m: gust.late_mean_deviation_m  # mean deviation over the gust's last 5 s
  recovered: {path: recovered, worst: min}
  nmpc_failures: nmpc_failures
  nmpc_over_period: nmpc_over_period
