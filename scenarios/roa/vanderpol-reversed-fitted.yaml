# Reversed Van der Pol oscillator with a quartic V fitted by Ceres:
# V = m(x)^T L^T L m(x) + delta |x|^2, m = [x1, x2, x1^2, x1 x2, x2^2], trained on trajectories
# from {V0 <= 1.5 c0*} of the Lyapunov-equation V0. Run:
#   etsdre roa scenarios/roa/vanderpol-reversed-fitted.yaml --out DIR
name: roa-vanderpol-reversed-fitted
model: {name: vanderpol_reversed}
roa:
  candidate: fitted
  fit: {degree: 2, samples: 300, held_out: 300, region_factor: 1.5, decrease_rate: 0.05, margin: 0.02}
  level_set: {domain: {lower: [-4, -4], upper: [4, 4]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
