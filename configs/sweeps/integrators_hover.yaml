# Which integrator and tolerance is cheapest for a given accuracy on the SPINNER hover problem
# (the vehicle in a steady spinning hover under the hover controller), across seeds: each
# seed perturbs the initial state (1 sigma: 5 cm, 0.1 m/s, 0.05 rad, 0.2 rad/s). One method at
# one tolerance per case; the error is against the problem's tight reference from the same
# perturbed state. summary.json's cells are (method, tolerance): median error and work.
#   spinner-sweep configs/sweeps/integrators_hover.yaml -j 2 --out out/sweep-integrators-hover
study: spinner-integrators
set:
  problems.oscillator.enabled: false
  problems.rigid_body.enabled: false
  problems.spinner_hover.initial_perturbation.position_m: 0.05
  problems.spinner_hover.initial_perturbation.velocity_m_s: 0.1
  problems.spinner_hover.initial_perturbation.attitude_rad: 0.05
  problems.spinner_hover.initial_perturbation.rate_rad_s: 0.2
grid:
  study.method: [cvode-bdf, cvode-adams, arkode-erk, arkode-dp, arkode-verner, arkode-dirk, rk4]
  study.tolerances: [[1.0e-4], [1.0e-6], [1.0e-8]]
seeds: {from: 1, count: 5}
figures:
  error: problems.spinner_hover.{study.method}.0.error
  rhs_evals: problems.spinner_hover.{study.method}.0.rhs_evals
  steps: problems.spinner_hover.{study.method}.0.steps
  wall_s: problems.spinner_hover.{study.method}.0.wall_s
