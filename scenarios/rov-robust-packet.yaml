# The paper's ROV depth-tracking scenario (Sec. IV-B), offset-free (rov-offset-free.yaml: the net
# buoyancy and every other model error estimated as the disturbance d_hat of the heave and pitch
# equations and fed forward), designed for the uncertain plant of the +-50 % Monte Carlo at the
# paper's T = 0.2 s and event trigger. Against rov-offset-free.yaml: pitch-rate weight 60 in Q
# (damps the pitch loop that, on a vehicle with more fin effectiveness or less pitch inertia,
# forms a limit cycle at T = 0.2 s), gamma_margin 0.7, one-step estimator gain 1, and sigma = 1
# (the trigger holds the fin rate longer). The knobs were chosen on the coupled draws of seeds 1001 and 2001, not on the seed-1 test draws (docs/simulation.md,
# "Robustness to plant uncertainty", gives the counts and the commands). Between transmissions
# the actuator applies packets of the next 10 planned fin-rate commands (controller.hold:
# packet, as rov-packet.yaml) instead of rov-robust.yaml's zero-order hold; the hold too was
# chosen on seeds 1001 and 2001 (coupled: packet 200 + 199, generator 199 + 199, zoh 198 + 199).
# rate_limit: stops clamps every fin-rate command to the rates that keep the actuator position
# inside +-45 deg over the sampling interval (docs/simulation.md, "The fin-rate command at the
# stops"): without it a command into a stop winds the position up far beyond it.
# Run:  etsdre simulate scenarios/rov-robust-packet.yaml --out out/rov-robust-packet
#       etsdre montecarlo scenarios/rov-robust-packet.yaml --runs 200 --spread 0.5 --seed 1 --common-factor W,B0 --out out/rov-robust-packet-mc
name: rov-robust-packet
description: ROV depth tracking offset-free for the uncertain plant, packets of 10 planned commands, sigma = 1
model:
  name: rov
  factorization: paper
plant:
  initial_state: [0.5, 0, -1, 0]   # w [m/s], q [rad/s], z [m], theta [rad]
  initial_input: [0]               # fin angle [rad]
reference:
  - {state: z, type: steps, initial: -1.5, steps: [{t: 15, by: -1}, {t: 30, by: -1}]}
controller:
  Q: {z: 10, q: 60}  # on the depth error z - beta and the pitch rate q
  R: 10              # on the fin-rate command u~ of (25)
  alpha: 1.0e-4
  gamma: auto
  gamma_margin: 0.7  # gamma = 1.7 gamma*(X0)
  sigma: 1.0
  trigger: event
  saturation: augment
  on_infeasible: raise_gamma
  offset_free: disturbance_model
  disturbance_observer_gain: 1
  hold: packet
  packet_length: 10
  packet_law: resolved
  rate_limit: stops  # the fin-rate command keeps the fin position between its stops
simulation:
  sampling_time: 0.2
  t_final: 45
  output_dt: 0.02
