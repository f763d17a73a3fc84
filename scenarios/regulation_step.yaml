# Thesis 4.3.2, Fig. 4.54: force regulation with plain PBIC on k_e = 7 200 N/m (M = 500 kg, zeta = 1.2,
# K = 50 kN/m), 150 N step from touching; without pre-amplification (4.15) gives k_e/(K + k_e) f_r = 18.9 N.
name: regulation_step
description: "plain PBIC, 150 N step on 7 200 N/m, no pre-amplification (4.3.2)"
duration: 8.0
plant: {start: touching}
plate: {x_e: 0.13, k_e: 7200.0}
impedance: {target: force_tracking}
modifier: {name: none}
task:
  force: {profile: step, value: 0.0, amplitude: 150.0, start_time: 0.5}
