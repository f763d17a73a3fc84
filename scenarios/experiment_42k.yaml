# Thesis 5.3-5.6 experiment-like run: 500 N on 42 000 N/m with +/- 10 N sensor noise, experiment gains.
name: experiment_42k
description: "indirect adaptive, 500 N on 42 000 N/m, +/- 10 N noise, experiment gains"
duration: 20.0
seed: 1
plant: {start: touching, sensor_noise: 10.0}
plate: {x_e: 0.13, k_e: 42000.0}
controller: {law: npi, gains: experiment}
modifier: {name: indirect_adaptive}
task:
  force: {profile: constant, value: 500.0}
