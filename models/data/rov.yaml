# The ROV of the paper, Sec. IV-A: Table I (hydrodynamic) and Table II (physical) parameters,
# SI units, plus the forward speed v (held constant; the Monte Carlo does not perturb it).
# Must equal etsdre::Rov::DefaultParameters() (checked by tests/rov_test.cc).
# Use: etsdre::ParameterSet::FromYamlFile(".../share/etsdre/models/rov.yaml"), or in a scenario
#   model: {name: rov, parameters_file: rov.yaml}
M_qdot: -4.88     # kg m^2/rad
M_wdot: -1.93     # kg m
M_qabsq: -188.0   # kg m^2/rad   (M_q|q|)
M_wabsw: 3.18     # kg           (M_w|w|)
M_vq: -2.0        # kg m/rad
M_vw: 24.0        # kg
Z_qdot: -1.93     # kg m/rad
Z_wdot: -35.5     # kg
Z_qabsq: -0.632   # kg m/rad^2   (Z_q|q|)
Z_wabsw: -131.0   # kg/m         (Z_w|w|)
Z_vq: -5.22       # kg/rad
Z_vw: -28.6       # kg/m
M_vv: -6.15       # kg/rad
Z_vv: -6.15       # kg/(m rad)
x_G: 0.0          # m
z_G: 0.0196       # m
x_B: 0.0          # m
z_B: 0.0          # m
W: 299.0          # N
B0: 306.0         # N
m: 30.48          # kg
I_yy: 3.45        # kg m^2
v: 2.0            # m/s, forward speed (fixed operating condition)
