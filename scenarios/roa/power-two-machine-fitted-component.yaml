# Two-machine power system x1' = x2, x2' = -0.5 x2 - (sin(x1 + pi/3) - sin(pi/3)) on LyZNet's
# domain box [-2, 3] x [-3, 1.5]: the sextic V of power-two-machine-fitted-floor.yaml with a
# floor V >= 8 on the training states whose trajectories do not converge (fit.outside_level),
# alternated with the sampled level of the origin's component for 16 rounds (states added in the
# band |V - c| <= 0.05 c), and certified on the origin's component of {V <= c} only
# (certificate.region: component). True region: a 200 x 200 simulation grid. Run:
#   etsdre roa scenarios/roa/power-two-machine-fitted-component.yaml --no-validate --out DIR
name: roa-power-two-machine-fitted-component
model: {name: power_two_machine}
roa:
  candidate: fitted
  fit: {degree: 3, samples: 600, held_out: 300, sampling: domain, outside_level: 8, rounds: 16,
        boundary_samples: 200, boundary_band: 0.05}
  level_set: {domain: {lower: [-2, -3], upper: [3, 1.5]}}
  certificate: {region: component}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 60}
  true_region_grid: 200
  slices: [[x1, x2]]
