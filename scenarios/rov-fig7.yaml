# The paper's Fig. 7: steps and damped sinusoids. The paper gives no formula; this one is ours
# (docs/paper-scenario.md): beta(t) = -1.5 - 1(t >= 15)
#   + 0.5 e^{-0.1 (t - 30)} sin(0.8 (t - 30)) 1(t >= 30), t_f = 60 s, sigma = 0.35,
# realised as a reference exosystem (a step state and a damped-oscillator pair).
name: rov-fig7
description: ROV depth tracking of steps and a damped sinusoid, sigma = 0.35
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
simulation:
  sampling_time: 0.2
  t_final: 60
  output_dt: 0.02
