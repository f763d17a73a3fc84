# Thesis ch. 5 benchmark (5.4.3, Figs 5.14/5.15): indirect adaptive force regulation at 1000 N on the
# 70 000 N/m plate at x_e = 0.13 m, starting just touching, with the thesis's gains.
name: benchmark
description: "indirect adaptive, 1000 N on 70 000 N/m, touching (thesis 5.4.3)"
duration: 20.0
control_period: 0.002
seed: 0
plant:
  start: touching
  sensor_noise: 0.0
plate: {x_e: 0.13, k_e: 70000.0, c_e: 0.0}
controller: {law: npi, gains: simulation}
impedance: {target: force_regulation}
modifier:
  name: indirect_adaptive
  parameters: {gamma_1: 2.0, gamma_2: 1.0, x_e_hat_0: 0.11, k_e_hat_0: 35000.0}
task:
  force: {profile: constant, value: 1000.0}
  position: {profile: hold}
