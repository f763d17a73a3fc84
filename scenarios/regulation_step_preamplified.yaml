# Thesis 4.3.2, Fig. 4.54 with the set-point pre-amplified by (K + k_e)/k_e (k_e assumed known).
name: regulation_step_preamplified
description: "plain PBIC, 150 N step on 7 200 N/m, pre-amplified (K + k_e)/k_e (4.3.2)"
duration: 8.0
plant: {start: touching}
plate: {x_e: 0.13, k_e: 7200.0}
impedance: {target: force_tracking}
modifier:
  name: none
  parameters: {pre_amplify: true, k_e_hat: 7200.0}
task:
  force: {profile: step, value: 0.0, amplitude: 150.0, start_time: 0.5}
