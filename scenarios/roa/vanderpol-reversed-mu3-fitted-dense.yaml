# Reversed Van der Pol oscillator, mu = 3: vanderpol-reversed-mu3-fitted-component.yaml with the
# fit's Levenberg-Marquardt run on the dense normal equations by etsdre itself
# (fit.linear_solver: parallel_normal_cholesky: J^T J on both cores with an AVX2 kernel; the
# result does not depend on fit.threads) and 20 rounds of alternation between the fit and the
# sampled level of the origin's component instead of 8; certified on the origin's component of
# {V <= c} (certificate.region: component).
# Run:
#   etsdre roa scenarios/roa/vanderpol-reversed-mu3-fitted-dense.yaml --no-validate --out DIR
name: roa-vanderpol-reversed-mu3-fitted-dense
model: {name: vanderpol_reversed, parameters: {mu: 3}}
roa:
  candidate: fitted
  fit: {degree: 4, samples: 1000, held_out: 300, region_factor: 6, rounds: 20, boundary_samples: 200,
        boundary_band: 0.05, linear_solver: parallel_normal_cholesky, threads: 2}
  level_set: {domain: {lower: [-4, -8], upper: [4, 8]}}
  certificate: {region: component}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
