# The paper's ROV (models/rov.h, eq. (17)-(19), Tables I-II) written as formulas (an expression
# model, docs/models.md), in the depth-tracking scenario of scenarios/rov-paper.yaml. The mass
# matrix M is inverted by its adjugate (M^-1 = adj(M)/det M); the SDC matrices "paper" and
# "depth_split" are the built-in's. It runs the same closed loop as the built-in `rov`.
# Run:  etsdre simulate scenarios/rov-expr.yaml --out out/rov-expr
name: rov-expr
description: ROV depth tracking with the plant as formulas, sigma = 0.35
model:
  name: rov_expr
  states:
    - {name: w, unit: m/s}
    - {name: q, unit: rad/s}
    - {name: z, unit: m}
    - {name: theta, unit: rad}
  inputs:
    - {name: fin_angle, unit: rad, lower: -0.7853981633974483, upper: 0.7853981633974483}
  disturbances: [heave_acceleration, pitch_acceleration]
  parameters:
    {
    M_qdot: -4.88, M_wdot: -1.93, M_qabsq: -188.0, M_wabsw: 3.18,
    M_vq: -2.0, M_vw: 24.0, Z_qdot: -1.93, Z_wdot: -35.5,
    Z_qabsq: -0.632, Z_wabsw: -131.0, Z_vq: -5.22, Z_vw: -28.6,
    M_vv: -6.15, Z_vv: -6.15, x_G: 0.0, z_G: 0.0196,
    x_B: 0.0, z_B: 0.0, W: 299.0, B0: 306.0,
    m: 30.48, I_yy: 3.45, v: 2.0
    }
  fixed_parameters: [v]
  definitions:
    # M = [m11, m12; m21, m22] and the constant forces of (17)
    m11: m - Z_wdot
    m12: -m*x_G - Z_qdot
    m21: -m*x_G - M_wdot
    m22: I_yy - M_qdot
    det: m11*m22 - m12*m21
    heave_bias: W - B0
    pitch_bias: x_B*B0 - x_G*W
    righting: z_G*W - z_B*B0
    # columns w and q of F1' (paper (18)): heave row h, pitch row p
    cw_h: Z_wabsw*abs(w) + Z_vw*v
    cw_p: M_wabsw*abs(w) + M_vw*v
    cq_h: Z_qabsq*abs(q) + Z_vq*v + m*(z_G*q + v)
    cq_p: M_qabsq*abs(q) + M_vq*v - m*(x_G*v + z_G*w)
    # column theta of F2'
    ct_h: heave_bias*cosm1_over_x(theta)
    ct_p: pitch_bias*cosm1_over_x(theta) - righting*sinc(theta)
    heave: cw_h*w + cq_h*q + heave_bias*cos(theta)
    pitch: cw_p*w + cq_p*q + pitch_bias*cos(theta) - righting*sin(theta)
  f:
    - (m22*heave - m12*pitch)/det
    - (m11*pitch - m21*heave)/det
    - w*cos(theta) - v*sin(theta)
    - q
  b1:
    - v^2*(m22*Z_vv - m12*M_vv)/det
    - v^2*(m11*M_vv - m21*Z_vv)/det
    - 0
    - 0
  b2: [[1, 0], [0, 1], [0, 0], [0, 0]]
  w0:
    - (m22*heave_bias - m12*pitch_bias)/det
    - (m11*pitch_bias - m21*heave_bias)/det
  sdc:
    paper:
      - [(m22*cw_h - m12*cw_p)/det, (m22*cq_h - m12*cq_p)/det, 0, (m22*ct_h - m12*ct_p)/det]
      - [(m11*cw_p - m21*cw_h)/det, (m11*cq_p - m21*cq_h)/det, 0, (m11*ct_p - m21*ct_h)/det]
      - [cos(theta), 0, 0, -v*sinc(theta)]
      - [0, 1, 0, 0]
    depth_split:
      - [(m22*cw_h - m12*cw_p)/det, (m22*cq_h - m12*cq_p)/det, 0, (m22*ct_h - m12*ct_p)/det]
      - [(m11*cw_p - m21*cw_h)/det, (m11*cq_p - m21*cq_h)/det, 0, (m11*ct_p - m21*ct_h)/det]
      - [1, 0, 0, cosm1_over_x(theta)*w - v*sinc(theta)]
      - [0, 1, 0, 0]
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
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
