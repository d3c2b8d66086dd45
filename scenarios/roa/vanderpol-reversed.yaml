# Reversed Van der Pol oscillator (mu = 1): x1' = -x2, x2' = x1 - (1 - x1^2) x2. The origin's
# region of attraction is bounded by the unstable limit cycle. V from A^T P + P A = -I of the
# linearization (Drake's default). Run: etsdre roa scenarios/roa/vanderpol-reversed.yaml --out DIR
name: roa-vanderpol-reversed
model: {name: vanderpol_reversed}
roa:
  candidate: lyapunov_equation
  level_set: {domain: {lower: [-4, -4], upper: [4, 4]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
