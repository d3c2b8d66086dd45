# The paper's ROV depth-tracking scenario (rov-paper.yaml) with a tune: section: etsdre tune
# searches sigma, gamma / gamma*(X0), the depth-error weight Q and the SDC mixing weights for
# the Pareto front of transmission rate against the cost J of (4) measured with the paper's
# Q = R = 10 (docs/tuning.md). As a plain scenario it is the paper's sigma = 0.35 design.
# Run:  etsdre tune scenarios/rov-tune.yaml --out out/rov-tune
#       etsdre simulate scenarios/rov-tune.yaml --out out/rov
name: rov-tune
description: ROV depth tracking (Sec. IV-B) with the tuner's search space
model:
  name: rov
  factorization: paper
plant:
  initial_state: [0.5, 0, -1, 0]   # w [m/s], q [rad/s], z [m], theta [rad]
  initial_input: [0]               # fin angle [rad]
reference:
  - {state: z, type: steps, initial: -1.5, steps: [{t: 15, by: -1}, {t: 30, by: -1}]}
controller:
  Q: 10
  R: 10
  alpha: 1.0e-4
  gamma: auto
  gamma_margin: 1.0
  sigma: 0.35
  trigger: event
  saturation: augment
  on_infeasible: raise_gamma
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
tune:
  objective: cost                     # J with the scenario's Q = R = 10
  parameters:
    sigma: {min: 0.02, max: 1}
    gamma_ratio: {min: 1.05, max: 20}  # gamma / gamma*(X0), log scale
    Q: {min: 0.3, max: 1000}           # depth-error weight (R fixed: only Q/R matters)
    factorization: free                # convex combination of the ROV's SDC factorizations
  constraints:
    max_infeasible: 0                  # no sample where (8) has no admissible solution
    tracked_at_end: true               # |z - beta| < 0.1 m over the last 5 s
  front: {points: 15, min_rate: 0.06, max_rate: 1}
  search: {method: nlopt, explore: 384, local: cobyla, local_evaluations: 120, rounds: 2, seed: 1}
