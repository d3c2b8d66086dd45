# Reversed Van der Pol oscillator, mu = 3: the degree-8 V of
# vanderpol-reversed-mu3-fitted-degree4.yaml (m(x) the 14 monomials of degree 1..4, fitted by
# Ceres to J(x) = int |x(t)|^2 dt, normal equations by SuiteSparse) from 1000 training states in
# {V0 <= 6 c0*}, alternated with the sampled level of the origin's component for 8 rounds, and
# certified on the origin's component of {V <= c} only (certificate.region: component): valleys
# of V outside the true region do not cap the level. Run:
#   etsdre roa scenarios/roa/vanderpol-reversed-mu3-fitted-component.yaml --no-validate --out DIR
name: roa-vanderpol-reversed-mu3-fitted-component
model: {name: vanderpol_reversed, parameters: {mu: 3}}
roa:
  candidate: fitted
  fit: {degree: 4, samples: 1000, held_out: 300, region_factor: 6, rounds: 8, boundary_samples: 200,
        boundary_band: 0.05, linear_solver: sparse_normal_cholesky}
  level_set: {domain: {lower: [-4, -8], upper: [4, 8]}}
  certificate: {region: component}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
