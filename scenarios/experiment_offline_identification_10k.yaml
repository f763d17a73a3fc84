# Thesis 5.3.3, Figs 5.5/5.6 (experiment): off-line identification (5.16-5.22), then regulation with (5.7),
# 500 N on the low stiffness plate (~10 000 N/m) from 2 cm above it, with the thesis's experimental gains.
# Every constant and its source (thesis section/equation, or 'assumed: why'):
#   duration 30.0 s: thesis 5.3.2/5.3.3: two 10 s identification steps ('the same procedure as outlined in the
#     simulation study', Fig. 5.2), then 10 s of regulation
#   f_r = 500 N: thesis 5.3.3 'apply a 500N force', the benchmark test 5.4.4, 5.5.3, 5.6.3 and 5.6.4 repeat
#   plate k_e = 10 000 N/m, c_e = 0: thesis 3.5 / 5.3.3, the low stiffness plate '~10 000 N/m' (a simply supported
#     aluminium plate: pure stiffness, Fig. 3.6)
#   plate x_e = 0.13 m: assumed: the simulations' location (5.3.2); the experiments give none and only x - x_e matters
#   start.gap = 0.02 m: thesis 5.3.3 'initially placed approximately 0.5 to 2 cm away'; 2 cm on this plate, whose
#     probe x_ei = -0.050 m is '3 cm into the environment' (assumed: the experiments' coordinate is up-positive
#     from the start; docs/assumptions.md, 'The experiment scenarios')
#   sensor_noise 10 N: thesis 3.1, the sensor reads 0-700 N 'with +/- 10 N of noise' (uniform: docs/assumptions.md)
#   seed 1: assumed: the noise seed of the experiment-like runs these files replace
#   controller.gains experiment: thesis 4.2.8 (src/hydro/control/gains.yaml, set 'experiment')
#   impedance force_regulation: assumed: the thesis gives no target impedance for its experiments; the ch. 5 target
#     (src/hydro/impedance/impedance.yaml: M = 500 kg, K = 10 000 N/m, C = 12 649 N s/m), in the scheme's form
#   modifier parameters: beside each below (the rest: src/hydro/modifiers/modifiers.yaml, each with its source)
name: experiment_offline_identification_10k
description: "off-line identification, 500 N on 10 000 N/m from 2 cm above, +/- 10 N noise, experiment gains (thesis 5.3.3, Figs 5.5/5.6)"
duration: 30.0
seed: 1
plant:
  start: {gap: 0.02}
  sensor_noise: 10.0
plate: {x_e: 0.13, k_e: 10000.0, c_e: 0.0}
controller: {law: npi, gains: experiment}
impedance: {target: force_regulation}
modifier:
  name: offline_identification
  parameters:
    # thesis 5.3.3 follows 'the same procedure as outlined in the simulation study': 10 s per step (5.3.2,
    #   Fig. 5.2)
    phase_duration: 10.0
    # thesis 5.3.3: x_ei = -0.050 m, up-positive from the start (assumed, as start.gap): 5 cm past the start,
    #   3 cm into the plate
    probe_depth: 0.05
    # thesis 5.3.3: step (ii) changes 'the reference force from zero to f_r = 500 N'
    identification_force: 500.0
task:
  force: {profile: constant, value: 500.0}
  position: {profile: hold}
