# The paper's ROV depth-tracking scenario (Sec. IV-B), offset-free (rov-offset-free.yaml), with
# an actuator that runs the design model between transmissions (controller.hold: generator,
# Lunze and Lehmann 2010, sampled; synthesis/simulation/actuator_hold.h, docs/simulation.md).
# A message carries the measured plant state, the exosystem state [z_d; d_hat] and the gain
# K = [K1, K2] of its sample (4 + 3 + 8 = 15 numbers); between messages the actuator integrates
# the nonlinear design model over each sample and applies -K [xi_hat - H_d z; z]; the trigger
# compares the candidate with that plan. Q = R = 10 as the paper: J is the paper's cost (4).
# Measured: 22 of 225 samples transmit (90.2 % fewer), J = 76.75 (the paper-form periodic SDRE:
# 79.83), payload 330 numbers. tests/hold_test.cc asserts <= 45 messages at J <= 1.05 x 79.83.
# Run:  etsdre simulate scenarios/rov-generator.yaml --out out/rov-generator
name: rov-generator
description: ROV depth tracking offset-free with an actuator-side model-based generator, sigma = 0.35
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
  hold: generator
  hold_model: nonlinear
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
