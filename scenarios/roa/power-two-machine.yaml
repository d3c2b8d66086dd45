# Two-machine power system: x1' = x2, x2' = -0.5 x2 - (sin(x1 + pi/3) - sin(pi/3)). The region
# of attraction is bounded by the stable manifolds of the saddles at x1 = pi/3 and x1 = -5 pi/3.
# V from A^T P + P A = -I. Run: etsdre roa scenarios/roa/power-two-machine.yaml --out DIR
name: roa-power-two-machine
model: {name: power_two_machine}
roa:
  candidate: lyapunov_equation
  level_set: {domain: {lower: [-2, -3], upper: [2, 3]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 60}
  true_region_grid: 200
  slices: [[x1, x2]]
