# Controlled Van der Pol oscillator (mu = 1) made to track a sinusoid on x1 instead of its
# limit cycle; no input bound, so no augmentation: the command is u itself.
name: vanderpol-sine
description: Van der Pol oscillator tracking 0.5 sin(0.5 t) on x1, sigma = 0.35
model:
  name: vanderpol
  factorization: standard
plant:
  initial_state: [1.5, 0]
reference:
  - {state: x1, type: sine, amplitude: 0.5, frequency: 0.5, phase: 0}
controller:
  Q: 10
  R: 1
  alpha: 1.0e-3
  gamma: auto
  gamma_margin: 1.0
  sigma: 0.35
  trigger: event
  on_infeasible: raise_gamma
simulation:
  sampling_time: 0.05
  t_final: 30
  output_dt: 0.05
