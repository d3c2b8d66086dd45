# Parrilo's system written as formulas (an expression model, docs/models.md): the same field as
# the built-in `parrilo`, x' = -x + y, y' = 0.1 x - 2 y - x^2 - 0.1 x^3, with V = x^2 + y^2.
# Run:
#   etsdre roa scenarios/roa/parrilo-expr.yaml --out DIR
name: roa-parrilo-expr
model:
  name: parrilo_expr
  states: [x, y]
  f:
    - -x + y
    - 0.1*x - 2*y - x^2 - 0.1*x^3
  sdc:
    standard:
      - [-1, 1]
      - [0.1 - x - 0.1*x^2, -2]
roa:
  candidate: quadratic
  P: [[1, 0], [0, 1]]
  level_set: {domain: {lower: [-4, -4], upper: [4, 4]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 60}
  true_region_grid: 200
  slices: [[x, y]]
