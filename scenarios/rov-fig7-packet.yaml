# The paper's Fig. 7 scenario (rov-fig7.yaml: steps and a damped sinusoid), offset-free
# (controller.offset_free) with packetized predictive control (controller.hold: packet, as
# rov-packet.yaml). The actuator's exosystem copy runs the damped oscillator between messages
# (z_{i+1} = e^{F_d T} z_i); only the start of the sinusoid at t = 30 s and the step are unknown
# to it. Q = R = 10 as the paper: J is the paper's cost (4).
# Measured: 40 of 300 samples transmit (86.7 % fewer; the paper claims 67.86 %), J = 50.46
# (the paper-form periodic SDRE on rov-fig7.yaml: 56.12), payload 400 numbers.
# tests/hold_test.cc asserts >= 67.86 % fewer at J <= 1.05 x the periodic J.
# Run:  etsdre simulate scenarios/rov-fig7-packet.yaml --out out/rov-fig7-packet
name: rov-fig7-packet
description: ROV Fig. 7 offset-free with packets of 10 planned commands, sigma = 0.35
model:
  name: rov
  factorization: paper
plant:
  initial_state: [0.5, 0, -1, 0]
  initial_input: [0]
reference:
  - {state: z, type: steps, initial: -1.5, steps: [{t: 15, by: -1}]}
  - {state: z, type: damped_sine, start: 30, amplitude: 0.5, decay: 0.1, frequency: 0.8, phase: 0}
controller:
  Q: 10
  R: 10
  alpha: 1.0e-4
  gamma: auto
  gamma_margin: 1.0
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
  t_final: 60
  output_dt: 0.02
