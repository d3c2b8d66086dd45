# Reversed Van der Pol oscillator with a sextic V fitted by Ceres: degree-3 monomials
# m(x) (9 of them), V = m^T L^T L m + delta |x|^2, trained on 1000 trajectories from
# {V0 <= 2.8 c0*} of the Lyapunov-equation V0 (a training region reaching the limit cycle).
# The interval certificate proves the level. Run:
#   etsdre roa scenarios/roa/vanderpol-reversed-fitted-cubic.yaml --out DIR
name: roa-vanderpol-reversed-fitted-cubic
model: {name: vanderpol_reversed}
roa:
  candidate: fitted
  fit: {degree: 3, samples: 1000, held_out: 300, region_factor: 2.8, decrease_rate: 0.05, margin: 0.02}
  level_set: {domain: {lower: [-4, -4], upper: [4, 4]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
