# Torque-limited inverted pendulum (|u| <= 3 N m, weaker than m g l = 9.81 N m): bring it from
# 0.1 rad to upright and then to a 0.15 rad set-point, event-triggered, with input augmentation.
name: pendulum
description: inverted pendulum, set-point steps, sigma = 0.5
model:
  name: pendulum
  factorization: sinc
plant:
  initial_state: [0.1, 0]
  initial_input: [0]
reference:
  - {state: theta, type: steps, initial: 0, steps: [{t: 4, to: 0.15}]}
controller:
  Q: 20
  R: 1
  alpha: 1.0e-3
  gamma: auto
  gamma_margin: 1.0
  sigma: 0.5
  trigger: event
  saturation: augment
  on_infeasible: raise_gamma
simulation:
  sampling_time: 0.05
  t_final: 12
  output_dt: 0.01
