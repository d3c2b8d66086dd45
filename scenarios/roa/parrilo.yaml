# Parrilo's system: x' = -x + y, y' = 0.1 x - 2 y - x^2 - 0.1 x^3, with V = x^2 + y^2. The saddle
# at x = y = -5 + sqrt(6) bounds the region of attraction. Run:
#   etsdre roa scenarios/roa/parrilo.yaml --out DIR
name: roa-parrilo
model: {name: parrilo}
roa:
  candidate: quadratic
  P: [[1, 0], [0, 1]]
  level_set: {domain: {lower: [-4, -4], upper: [4, 4]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 60}
  true_region_grid: 200
  slices: [[x, y]]
