# Thesis 5.6.3, Fig. 5.67 (experiment): integral-based reference modification (5.67/5.69), 500 N on the high
# stiffness plate (~42 000 N/m) from 0.5 cm above it, with the thesis's experimental gains.
# Every constant and its source (thesis section/equation, or 'assumed: why'):
#   duration 20.0 s: assumed: as the ch. 5 simulation runs (claims_ch5.yaml cases); the figures' time axes are
#     not in the thesis text
#   f_r = 500 N: thesis 5.3.3 'apply a 500N force', the benchmark test 5.4.4, 5.5.3, 5.6.3 and 5.6.4 repeat
#   plate k_e = 42 000 N/m, c_e = 0: thesis 3.5 / 5.3.3, the high stiffness plate '~42 000 N/m' (a simply supported
#     aluminium plate: pure stiffness, Fig. 3.6)
#   plate x_e = 0.13 m: assumed: the simulations' location (5.3.2); the experiments give none and only x - x_e matters
#   start.gap = 0.005 m: thesis 5.3.3 'initially placed approximately 0.5 to 2 cm away'; 0.5 cm on this plate, which
#     5.3.3 identified at x_e_hat = -0.0050 m (assumed: the experiments' coordinate is up-positive from the start;
#     docs/assumptions.md, 'The experiment scenarios')
#   sensor_noise 10 N: thesis 3.1, the sensor reads 0-700 N 'with +/- 10 N of noise' (uniform: docs/assumptions.md)
#   seed 1: assumed: the noise seed of the experiment-like runs these files replace
#   controller.gains experiment: thesis 4.2.8 (src/hydro/control/gains.yaml, set 'experiment')
#   impedance force_regulation: assumed: the thesis gives no target impedance for its experiments; the ch. 5 target
#     (src/hydro/impedance/impedance.yaml: M = 500 kg, K = 10 000 N/m, C = 12 649 N s/m), in the scheme's form
#   modifier parameters: beside each below (the rest: src/hydro/modifiers/modifiers.yaml, each with its source)
name: experiment_integral_42k
description: "integral-based reference modification, 500 N on 42 000 N/m from 0.5 cm above, +/- 10 N noise, experiment gains (thesis 5.6.3, Fig. 5.67)"
duration: 20.0
seed: 1
plant:
  start: {gap: 0.005}
  sensor_noise: 10.0
plate: {x_e: 0.13, k_e: 42000.0, c_e: 0.0}
controller: {law: npi, gains: experiment}
impedance: {target: force_regulation}
modifier:
  name: integral
  parameters:
    gamma: 5.0e-6  # thesis 5.6.3: Gamma = 5e-6, tuned on the low stiffness plate and kept on the high
task:
  force: {profile: constant, value: 500.0}
  position: {profile: hold}
