# The paper's ROV depth-tracking scenario (Sec. IV-B) with offset-free tracking: the net
# buoyancy W - B0 (the model's constant disturbance w0) is estimated at each sample from the
# measured state and the design model and fed forward (controller.offset_free, docs/scenarios.md;
# synthesis/control/tracking_form.h and disturbance_estimator.h). Otherwise rov-paper.yaml, as
# docs/paper-scenario.md pins it. gamma = 1 as printed has no admissible
# solution (docs/paper-notes.md): this file uses gamma: auto, i.e. (1 + gamma_margin) times the smallest admissible gamma at X(0).
# Run:  etsdre simulate scenarios/rov-offset-free.yaml --out out/rov-offset-free
name: rov-offset-free
description: ROV depth tracking offset-free (estimated buoyancy), beta(t) = -1.5 - 1(t >= 15) - 1(t >= 30), sigma = 0.35
model:
  name: rov
  factorization: paper
plant:
  initial_state: [0.5, 0, -1, 0]   # w [m/s], q [rad/s], z [m], theta [rad]
  initial_input: [0]               # fin angle [rad]
reference:
  - {state: z, type: steps, initial: -1.5, steps: [{t: 15, by: -1}, {t: 30, by: -1}]}
controller:
  Q: 10              # on the depth error z - beta
  R: 10              # on the fin-rate command u~ of (25)
  alpha: 1.0e-4
  gamma: auto
  gamma_margin: 1.0  # gamma = 2 gamma*(X0): docs/paper-notes.md explains the choice
  sigma: 0.35
  trigger: event
  saturation: augment
  on_infeasible: raise_gamma
  offset_free: disturbance_model
  disturbance_observer_gain: 0.5
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
