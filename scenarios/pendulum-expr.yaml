# The torque-limited inverted pendulum of scenarios/pendulum.yaml written as formulas (an
# expression model, docs/models.md): theta'' = (g/l) sin(theta) - b omega/(m l^2)
# + (u + w)/(m l^2), |u| <= 3 N m. It runs the same closed loop as the built-in `pendulum`.
name: pendulum-expr
description: inverted pendulum as formulas, set-point steps, sigma = 0.5
model:
  name: pendulum_expr
  states:
    - {name: theta, unit: rad}
    - {name: omega, unit: rad/s}
  inputs:
    - {name: torque, unit: N m, lower: -3, upper: 3}
  disturbances:
    - {name: torque_disturbance, unit: N m}
  parameters: {m: 1.0, l: 1.0, g: 9.81, b: 0.1}
  definitions:
    g_over_l: g/l
    inv_inertia: 1/(m*l^2)
    damping: b*inv_inertia
  f:
    - omega
    - g_over_l*sin(theta) - damping*omega
  b1: [0, inv_inertia]
  b2: [0, inv_inertia]
  sdc:
    sinc:
      - [0, 1]
      - [g_over_l*sinc(theta), -damping]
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
