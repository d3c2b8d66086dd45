# Two-machine power system x1' = x2, x2' = -0.5 x2 - (sin(x1 + pi/3) - sin(pi/3)) on LyZNet's
# domain box [-2, 3] x [-3, 1.5]: power-two-machine-fitted-component.yaml (the sextic V with the
# floor V >= 8 where trajectories do not converge, certified on the origin's component of
# {V <= c}) with the decrease condition Vdot <= -0.1 V instead of -0.05 V, 6 rounds of
# alternation with the sampled component level, and the fit's Levenberg-Marquardt on the dense
# normal equations on two threads (fit.linear_solver: parallel_normal_cholesky; the result does
# not depend on fit.threads). True region: a 200 x 200 simulation grid. Run:
#   etsdre roa scenarios/roa/power-two-machine-fitted-decrease.yaml --no-validate --out DIR
name: roa-power-two-machine-fitted-decrease
model: {name: power_two_machine}
roa:
  candidate: fitted
  fit: {degree: 3, samples: 600, held_out: 300, sampling: domain, outside_level: 8, rounds: 6,
        boundary_samples: 200, boundary_band: 0.05, decrease_rate: 0.1,
        linear_solver: parallel_normal_cholesky, threads: 2}
  level_set: {domain: {lower: [-2, -3], upper: [3, 1.5]}}
  certificate: {region: component}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 60}
  true_region_grid: 200
  slices: [[x1, x2]]
