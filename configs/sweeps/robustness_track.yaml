# How robust is the tracking to a wrong model? The lemniscate at 2.0 m/s peak (one lap at
# constant speed between the ramps; no INDI ablation) on the state feed, with the controller's
# model wrong by 100 random draws, each with its own noise seed:
#   mass +/-15 %, inertia +/-20 % (every entry of J), k_t +/-10 %, k_y +/-20 %: what the flight
#   stack believes (controller.model_error.*, scale factors on the plant's values);
#   the believed centre of mass up to 1 cm from the true one (uniform in a 1 cm ball);
#   the motors' time constant x0.5..x2 (log-uniform about 0.03 s): no controller models the
#   motor lag, so this mismatch is the plant's motors being faster or slower than nominal;
#   the FCU IMU's biases at the datasheet bounds (+/-0.5 deg/s, +/-20 mg; a sign per axis), on
#   top of the drawn turn-on biases.
# Goals (issue 14): p95 RMS <= 0.10 m, worst <= 0.13 m, no crash, no NMPC fallback.
#   spinner-sweep configs/sweeps/robustness_track.yaml -j 2 --out out/sweep-robustness-track
study: spinner-track
set:
  study.trials: 1
  study.ablation: false
  study.laps: 1
draws:
  count: 100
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
  rms_m: rms_error_m.0
  max_m: max_error_m.0
  nmpc_failures: nmpc_failures
  nmpc_over_period: nmpc_over_period
  nmpc_p99_ms: nmpc_solve_ms.p99
  yaw_rate_rad_s: mean_yaw_rate_rad_s
