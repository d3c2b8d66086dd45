# The numbers the paper ("event-triggered H-infinity ROV depth control") prints, which
# `etsdre reproduce-paper` sets beside its own (report.md, table3/table3.csv). Read by
# benchmarks/paper/paper_values.h; installed as share/etsdre/benchmarks/paper/paper_values.yaml.
# Each entry says where in the paper the number is printed. Only the paper's numbers live here;
# the experiment's own settings (gammas checked, sweep, windows) are in reproduce.cc.

# The attenuation level of (8) printed with the simulation parameters (gamma = 1).
gamma: 1

# Table III: reduction of transmissions (%) and cost J for each sigma of the trigger (11).
# The paper labels sigma = 1 periodic (0 % reduction).
table3:
  - {sigma: 1, reduction_percent: 0, cost: 32.16}
  - {sigma: 0.9, reduction_percent: 70, cost: 35.49}
  - {sigma: 0.5, reduction_percent: 74.4, cost: 37.16}
  - {sigma: 0.35, reduction_percent: 76, cost: 38.54}

# The text on Fig. 6 (100 plants, parameters within +-50 %, sigma = 0.35): the mean MSE over
# the runs and the MSE of the nominal plant. That all runs track is read from the figure.
fig6:
  mean_mse: 0.0094
  nominal_mse: 0.0091

# The text on Fig. 7 (steps and damped sinusoids): the reduction of transmissions (%).
fig7:
  reduction_percent: 67.86
