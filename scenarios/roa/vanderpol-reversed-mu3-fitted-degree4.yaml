# Reversed Van der Pol oscillator, mu = 3, with a degree-8 V = |L m(x)|^2 + delta |x|^2 fitted by
# Ceres (m(x) the 14 monomials of degree 1..4) to the maximal Lyapunov function
# J(x) = int |x(t)|^2 dt, from 1000 training states in {V0 <= 5 c0*} of the Lyapunov-equation V0
# (the region's tips lie outside {V0 <= 2.8 c0*}), alternated with its level for 8 rounds
# (states added near {V = c*} and the minimizer). The interval certificate proves the level. Run:
#   etsdre roa scenarios/roa/vanderpol-reversed-mu3-fitted-degree4.yaml --no-validate --out DIR
name: roa-vanderpol-reversed-mu3-fitted-degree4
model: {name: vanderpol_reversed, parameters: {mu: 3}}
roa:
  candidate: fitted
  fit: {degree: 4, samples: 1000, held_out: 300, region_factor: 5, rounds: 8, boundary_samples: 200,
        boundary_band: 0.05}
  level_set: {domain: {lower: [-4, -8], upper: [4, 8]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
