model: {name: pendulum}
simulation: {t_final: 1e308, output_dt: 1e-20}
