# Two-machine power system x1' = x2, x2' = -0.5 x2 - (sin(x1 + pi/3) - sin(pi/3)) on LyZNet's
# domain box [-2, 3] x [-3, 1.5] (examples/ of the lyznet repository), with a sextic V fitted by
# Ceres to the maximal Lyapunov function J(x) = int |x(t)|^2 dt from 600 training states uniform
# in the box, alternated with its level for 3 rounds. True region: a 200 x 200 simulation grid.
# The interval certificate proves the level. Run:
#   etsdre roa scenarios/roa/power-two-machine-fitted.yaml --no-validate --out DIR
name: roa-power-two-machine-fitted
model: {name: power_two_machine}
roa:
  candidate: fitted
  fit: {degree: 3, samples: 600, held_out: 300, sampling: domain, rounds: 3, boundary_samples: 200,
        boundary_band: 0.1}
  level_set: {domain: {lower: [-2, -3], upper: [3, 1.5]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 60}
  true_region_grid: 200
  slices: [[x1, x2]]
