# Thesis 4.3.1, Fig. 4.52: free-space force step. The plate is out of reach (1 m below the base), so
# f = 0 and the tool must move like the target impedance M = 125 kg, zeta = 0.3, K = 500 N/m driven by
# the force-set-point step: x - x0 = f_r/K (1 - e^(-zeta w t) ...), overshoot 37.2 %, period 3.29 s.
name: free_space_step
description: "free-space force step 20 N (4.3.1, M = 125 kg, zeta = 0.3, K = 500 N/m)"
duration: 10.0
plant:
  start: {xyz: [1.25, 0.0, -0.13]}
plate: {x_e: 1.0, k_e: 70000.0}
impedance: {target: free_space}
modifier: {name: none}
task:
  force: {profile: step, value: 0.0, amplitude: 20.0, start_time: 0.5}
  position: {profile: hold}
