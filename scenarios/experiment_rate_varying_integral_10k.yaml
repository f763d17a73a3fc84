# Thesis 5.6.4, Fig. 5.73 (experiment): rate-varying integral (5.70), 500 N on the low stiffness plate
# (~10 000 N/m) from 2 cm above it, with the thesis's experimental gains.
# Every constant and its source (thesis section/equation, or 'assumed: why'):
#   duration 20.0 s: assumed: as the ch. 5 simulation runs (claims_ch5.yaml cases); the figures' time axes are
#     not in the thesis text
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
name: experiment_rate_varying_integral_10k
description: "rate-varying integral, 500 N on 10 000 N/m from 2 cm above, +/- 10 N noise, experiment gains (thesis 5.6.4, Fig. 5.73)"
duration: 20.0
seed: 1
plant:
  start: {gap: 0.02}
  sensor_noise: 10.0
plate: {x_e: 0.13, k_e: 10000.0, c_e: 0.0}
controller: {law: npi, gains: experiment}
impedance: {target: force_regulation}
modifier:
  name: rate_varying_integral
  parameters:
    # assumed: 5.6.4 gives alpha for its simulations (Fig. 5.69) and none for the experiments (Figs
    #   5.73/5.74); the only value given (docs/assumptions.md)
    alpha: 0.08
    # assumed: no experimental Gamma in 5.6.4; its simulation 7e-4 (Fig. 5.69) times the plain integral's
    #   experiment/simulation ratio 5e-6/7e-5 (5.6.3/5.6.2): 10x the experimental plain gain, as 7e-4 is 10x
    #   7e-5 (docs/assumptions.md)
    gamma: 5.0e-5
task:
  force: {profile: constant, value: 500.0}
  position: {profile: hold}
