# xdot = -x + x^3 with V = x^2: the exact answer is c* = 1 (equilibria at +-1 bound the
# region of attraction (-1, 1)). Run: etsdre roa scenarios/roa/cubic.yaml --out DIR
name: roa-cubic
model: {name: cubic_1d}
roa:
  candidate: quadratic
  P: [[1]]
  level_set: {domain: {lower: [-3], upper: [3]}}
  validation: {samples_at_c_star: 400, samples_per_level: 100, bisection_steps: 6, final_samples: 400, horizon: 40}
