# A three-state system (Hachicho and Tibken 2002): x1' = -x2, x2' = -x3,
# x3' = -0.915 x1 + (1 - 0.915 x1^2) x2 - x3. V from A^T P + P A = -I. The linearization's
# slowest modes decay as e^{-0.022 t} (eigenvalues -0.022 +- 0.978i, -0.956): runs are simulated
# 1200 s. The true region's volume in the domain box: 20000 uniform simulated states
# (true_region_samples). Run:
#   etsdre roa scenarios/roa/hachicho3.yaml --out DIR
name: roa-hachicho3
model: {name: hachicho3}
roa:
  candidate: lyapunov_equation
  level_set: {domain: {lower: [-3, -3, -3], upper: [3, 3, 3]}}
  validation: {samples_at_c_star: 1000, samples_per_level: 200, bisection_steps: 8, final_samples: 1000, horizon: 1200}
  true_region_samples: 20000
  slices: [[x1, x2]]
