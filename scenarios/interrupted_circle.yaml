# Thesis 4.3.3, Fig. 4.56: circular trajectory in the vertical XZ plane with the 7 200 N/m plate cutting
# it in half; M = 50 kg, zeta = 1, K = 1000 N/m, f_r = 0 (minimise the interaction force). Radius 5 cm
# and 10 s per revolution are assumed (the thesis gives neither). Starts at the top of the circle.
name: interrupted_circle
description: "interrupted circular trajectory, plate at the circle's centre (4.3.3)"
duration: 22.0
plant:
  start: {xyz: [1.25, 0.0, -0.08]}
plate: {x_e: 0.13, k_e: 7200.0}
impedance: {target: interrupted_circle}
modifier: {name: none}
task:
  force: {profile: constant, value: 0.0}
  position: {profile: circle, center: [1.25, 0.0, -0.13], radius: 0.05, period: 10.0, phase_deg: 90.0, start_time: 1.0}
