# Reversed Van der Pol oscillator, mu = 3, with a sextic V fitted by Ceres to the maximal Lyapunov
# function J(x) = int |x(t)|^2 dt (training states from {V0 <= 2.8 c0*} of the Lyapunov-equation
# V0), alternated with its level for 4 rounds (states added near {V = c*} and the minimizer).
# The interval certificate proves the level. Run:
#   etsdre roa scenarios/roa/vanderpol-reversed-mu3-fitted.yaml --no-validate --out DIR
name: roa-vanderpol-reversed-mu3-fitted
model: {name: vanderpol_reversed, parameters: {mu: 3}}
roa:
  candidate: fitted
  fit: {degree: 3, samples: 600, held_out: 300, region_factor: 2.8, rounds: 4, boundary_samples: 200,
        boundary_band: 0.05}
  level_set: {domain: {lower: [-4, -8], upper: [4, 8]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
