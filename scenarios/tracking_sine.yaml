# Thesis 4.3.2, Fig. 4.55: force tracking of a 0.1 Hz sine of 100 N amplitude on k_e = 7 200 N/m,
# pre-amplified. The mean 150 N keeps the tool in contact (the thesis does not give the offset).
name: tracking_sine
description: "plain PBIC, 150 +/- 100 N 0.1 Hz sine on 7 200 N/m, pre-amplified (4.3.2)"
duration: 25.0
plant: {start: touching}
plate: {x_e: 0.13, k_e: 7200.0}
impedance: {target: force_tracking}
modifier:
  name: none
  parameters: {pre_amplify: true, k_e_hat: 7200.0}
task:
  force: {profile: sine, value: 150.0, amplitude: 100.0, frequency: 0.1, start_time: 2.0}
