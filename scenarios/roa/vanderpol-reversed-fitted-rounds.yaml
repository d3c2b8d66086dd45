# Reversed Van der Pol oscillator (mu = 1) with a sextic V fitted by Ceres to the maximal Lyapunov
# function J(x) = int |x(t)|^2 dt of Vannelli and Vidyasagar (grad J . f = -|x|^2, J -> infinity
# at the limit cycle), alternated with its level: 8 rounds, each finding c* of the current fit,
# adding 250 simulated states from the band |V - c*| <= 0.05 c* and around the minimizer, and
# refitting from the current L; the fit with the largest {V < c*} is kept. The interval
# certificate proves the level. Run:
#   etsdre roa scenarios/roa/vanderpol-reversed-fitted-rounds.yaml --no-validate --out DIR
name: roa-vanderpol-reversed-fitted-rounds
model: {name: vanderpol_reversed}
roa:
  candidate: fitted
  fit: {degree: 3, samples: 1000, held_out: 300, region_factor: 2.8, decrease_rate: 0.05, margin: 0.02,
        rounds: 8, boundary_samples: 200, boundary_band: 0.05}
  level_set: {domain: {lower: [-4, -4], upper: [4, 4]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 40}
  slices: [[x1, x2]]
