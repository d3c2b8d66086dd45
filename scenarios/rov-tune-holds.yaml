# The tuner over the offset-free design's knobs: what the actuator does between transmissions
# (controller.hold), the trigger rule and its floor, the packet length, the disturbance
# observer's gain, besides sigma, gamma and the depth weight. The front says which hold and rule
# each design uses (pareto.csv columns hold, trigger_rule; message_size and payload count the
# numbers a message carries). References: the periodic baseline of this offset-free design and
# the paper-form periodic SDRE (offset_free none, zero-order hold, static rule).
# Run:  etsdre tune scenarios/rov-tune-holds.yaml --out out/rov-tune-holds   (docs/tuning.md)
name: rov-tune-holds
description: ROV depth tracking offset-free (estimated buoyancy), tuned over hold, trigger rule and observer
model:
  name: rov
  factorization: paper
plant:
  initial_state: [0.5, 0, -1, 0]   # w [m/s], q [rad/s], z [m], theta [rad]
  initial_input: [0]               # fin angle [rad]
reference:
  - {state: z, type: steps, initial: -1.5, steps: [{t: 15, by: -1}, {t: 30, by: -1}]}
controller:
  Q: 10              # J is measured with these weights whatever a design's own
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
  hold: zoh
  packet_length: 10
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
tune:
  objective: cost
  parameters:
    sigma: {min: 0.02, max: 1}
    gamma_ratio: {min: 1.3, max: 20}        # gamma / gamma*(X0), log scale
    Q: {min: 1, max: 100}                   # depth-error weight of the design (log)
    disturbance_observer_gain: {min: 0.3, max: 1}
    hold: [zoh, generator, packet]
    trigger_rule: [static, mixed, predictive]
    trigger_floor: {min: 0, max: 0.01}      # eps of mixed / predictive (cost-rate units)
    packet_length: {min: 2, max: 20}
  constraints:
    max_infeasible: 0
    tracked_at_end: true
  front: {points: 12, min_rate: 0.04, max_rate: 1}
  search: {method: nlopt, explore: 384, local: cobyla, local_evaluations: 60, rounds: 2, seed: 1}
