# Reversed Van der Pol oscillator, mu = 3: x1' = -x2, x2' = x1 - 3 (1 - x1^2) x2. The region of
# attraction is bounded by the unstable limit cycle (a relaxation oscillation, stretched along
# x2). V from A^T P + P A = -I. Run: etsdre roa scenarios/roa/vanderpol-reversed-mu3.yaml --out DIR
name: roa-vanderpol-reversed-mu3
model: {name: vanderpol_reversed, parameters: {mu: 3}}
roa:
  candidate: lyapunov_equation
  level_set: {domain: {lower: [-4, -8], upper: [4, 8]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
