# CI's sweep: four one-lap lemniscates at 2.0 m/s, the controller's model drawn wrong as in
# robustness_track.yaml (a short variant: one lap, no ablation). tests/tools/sweep runs it under
# `mpirun -np 2` and with `-j 2` and compares the tables bit for bit.
study: spinner-track
set:
  study.trials: 1
  study.ablation: false
  study.laps: 1
  # The table is compared bit for bit, so no figure may depend on the machine's load: the
  # NMPC's solve-time limit (0.5 s by default, wall clock) made one case fall back once under
  # MPI and not locally on a loaded machine. With 10 s only max_iterations (30) limits a solve.
  controller.nmpc.max_solve_time_s: 10.0
  replay.enabled: false   # four cases' replays are not what this sweep checks
draws:
  count: 4
  seed: 14
  keys:
    controller.model_error.mass: {uniform: [0.85, 1.15]}
    controller.model_error.inertia: {uniform: [0.8, 1.2]}
    controller.model_error.com_offset_m: {ball: 0.01, size: 3}
figures:
  rms_m: rms_error_m.0
  max_m: max_error_m.0
  nmpc_failures: nmpc_failures
