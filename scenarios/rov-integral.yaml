# The paper's ROV depth-tracking scenario (Sec. IV-B) with integral action: an integrator of the
# depth error q = int (z - beta) dt in the design state, weighed by controller.integral_weight
# (docs/scenarios.md; synthesis/control/tracking_form.h), conditional-integration anti-windup.
# Offset-free for any constant disturbance (the net buoyancy W - B0, or an unknown one), with no
# model of it; on the nominal plant it costs more than rov-offset-free.yaml (J 120.41 vs 70.78
# periodic: the integrator winds up over each 1 m step and the depth overshoots by 0.75 m;
# docs/simulation.md has the table). Otherwise rov-paper.yaml, gamma: auto as there.
# Run:  etsdre simulate scenarios/rov-integral.yaml --out out/rov-integral
name: rov-integral
description: ROV depth tracking offset-free (integral action on the depth error), beta(t) = -1.5 - 1(t >= 15) - 1(t >= 30), sigma = 0.35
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
  offset_free: integral
  integral_weight: 2.0   # Q_I: the smallest of 1, 2, 3, 5, 10 that settles below 0.1 mm by t = 60 s
  anti_windup: conditional
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
