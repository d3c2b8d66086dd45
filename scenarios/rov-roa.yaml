# Region of attraction of the paper's ROV loop (etsdre roa scenarios/rov-roa.yaml --out DIR).
# The paper's controller (Q = R = 10, alpha = 1e-4, sigma = 0.35, T = 0.2 s, 45 deg fin
# saturation by augmentation) holding a constant depth beta = -2 m. The ROA coordinates are the
# design-state error e = [w, q, z - beta, theta, fin_angle] - e_eq around the closed-loop equilibrium e_eq
# (net buoyancy leaves a steady depth offset); docs/roa.md explains the choice.
# Also a plain simulate scenario: etsdre simulate scenarios/rov-roa.yaml --out DIR.
name: rov-roa
description: ROV holding beta = -2 m; region of attraction of the event-triggered SDRE loop
model:
  name: rov
  factorization: paper
plant:
  initial_state: [0.5, 0, -1, 0]   # w [m/s], q [rad/s], z [m], theta [rad]
  initial_input: [0]
reference:
  - {state: z, type: constant, initial: -2}
controller:
  Q: 10
  R: 10
  alpha: 1.0e-4
  gamma: 10         # fixed (not auto) so that every sampled run uses the same controller
  sigma: 0.35
  trigger: event
  saturation: augment
  on_infeasible: raise_gamma
simulation:
  sampling_time: 0.2
  t_final: 30
  output_dt: 0.02
  rtol: 1.0e-8
  atol: 1.0e-10
  tracking_band: 0.1
  tracking_window: 5
roa:
  candidate: lyapunov_equation    # A^T P + P A = -I of the loop linearization (docs/roa.md: why not sdre_frozen)
  level_set:
    r_min: 1.0e-3
    domain: {lower: [-2, -1, -5, -1.2, -1.5], upper: [2, 1, 5, 1.2, 1.5]}
    starts: 16
    nlopt_max_evaluations: 1500
    ray_points: 60
  validation:
    samples_at_c_star: 1000
    samples_per_level: 500
    bisection_steps: 6
    c_upper: 100                  # absolute upper end of the bisection (c* is tiny, docs/roa.md)
    final_samples: 2000
    max_confirmations: 4
  slices: [[z, w], [z, theta], [z, fin_angle]]
