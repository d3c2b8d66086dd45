# rov-generator.yaml with a faster design, for the settled-window figures: R = 0.5 instead of 10
# on the fin rate (and sigma = 0.2), so the steps settle within the 10 s before each window and
# the mean |z - beta| is not limited by the settling tail (with R = 10 the periodic SDRE itself
# has 2.0 mm). J here is the cost (4) with this R, not the paper's weights.
# Measured: over the settled windows [10, 15), [25, 30), [40, 45) s the mean |z - beta| is
# 0.043 mm and 6 of their 75 samples transmit (8 %); all six have eta < 4e-6 (the static trigger
# firing at eta just above 0 at rest, docs/simulation.md); 31 of 225 samples transmit overall.
# tests/hold_test.cc asserts < 1 mm and <= 10 %.
# Run:  etsdre simulate scenarios/rov-generator-settled.yaml --out out/rov-generator-settled
#       scripts/settled_windows.py out/rov-generator-settled
name: rov-generator-settled
description: ROV depth tracking offset-free, generator hold, faster design R = 0.5, sigma = 0.2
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
  R: 0.5             # on the fin-rate command u~ of (25): 20 times cheaper than the paper's
  alpha: 1.0e-4
  gamma: auto
  gamma_margin: 1.0  # gamma = 2 gamma*(X0): docs/paper-notes.md explains the choice
  sigma: 0.2
  trigger: event
  saturation: augment
  on_infeasible: raise_gamma
  offset_free: disturbance_model
  disturbance_observer_gain: 0.5
  hold: generator
  hold_model: nonlinear
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
