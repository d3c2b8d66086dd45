# The paper's ROV depth-tracking scenario (Sec. IV-B), offset-free (rov-offset-free.yaml), with
# packetized predictive control (controller.hold: packet, Quevedo and Nesic;
# synthesis/simulation/actuator_hold.h, docs/simulation.md): a message carries the next 10
# fin-rate commands of the design model simulated forward under the SDRE law solved again at
# each predicted state (packet_law: resolved); the actuator plays them in order, then holds the
# last; the trigger compares the candidate with the command the actuator applies. Q = R = 10 as
# the paper: J is the paper's cost (4).
# Measured: 20 of 225 samples transmit (91.1 % fewer), J = 71.33 (the paper-form periodic SDRE:
# 79.83), payload 200 numbers. tests/hold_test.cc asserts <= 45 messages at J <= 1.05 x 79.83.
# Run:  etsdre simulate scenarios/rov-packet.yaml --out out/rov-packet
name: rov-packet
description: ROV depth tracking offset-free with packets of 10 planned commands, sigma = 0.35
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
  hold: packet
  packet_length: 10
  packet_law: resolved
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
