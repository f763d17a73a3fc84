# Thesis 5.3.3, Figs 5.7/5.8 (experiment): off-line identification (5.16-5.22), then regulation with (5.7),
# 500 N on the high stiffness plate (~42 000 N/m) from 0.5 cm above it, with the thesis's experimental gains.
# Every constant and its source (thesis section/equation, or 'assumed: why'):
#   duration 30.0 s: thesis 5.3.2/5.3.3: two 10 s identification steps ('the same procedure as outlined in the
#     simulation study', Fig. 5.2), then 10 s of regulation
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
name: experiment_offline_identification_42k
description: "off-line identification, 500 N on 42 000 N/m from 0.5 cm above, +/- 10 N noise, experiment gains (thesis 5.3.3, Figs 5.7/5.8)"
duration: 30.0
seed: 1
plant:
  start: {gap: 0.005}
  sensor_noise: 10.0
plate: {x_e: 0.13, k_e: 42000.0, c_e: 0.0}
controller: {law: npi, gains: experiment}
impedance: {target: force_regulation}
modifier:
  name: offline_identification
  parameters:
    # thesis 5.3.3 follows 'the same procedure as outlined in the simulation study': 10 s per step (5.3.2,
    #   Fig. 5.2)
    phase_duration: 10.0
    # thesis 5.3.3: x_ei = -0.030 m, up-positive from the start (assumed, as start.gap): 3 cm past the start,
    #   2.5 cm into the plate
    probe_depth: 0.03
    identification_force: 600.0  # thesis 5.3.3: 'using x_e = -0.030 m and f_r = 600 N' on the stiff plate
task:
  force: {profile: constant, value: 500.0}
  position: {profile: hold}
