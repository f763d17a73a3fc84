# Joint position-control gains (thesis ch. 4.2). Every entry: value, unit, source.
#
# Units in which the thesis's numbers are read (the thesis prints no units for the gains):
#  - k_p in V/rad: with V/deg, one encoder count (0.028 deg) would ask for 26 V, far past the 3 V
#    saturation, and P control would be a relay; in V/rad the output saturates at e = 3/950 rad = 0.18 deg
#    and the deadband (~0.9 V) is overcome at e = 0.9/950 rad = 0.054 deg = 2 encoder counts, which is the
#    regulation limit the thesis reports for the P law and the 0.05 deg target of the NPI.
#  - k_i in V/(rad*s): the same angle unit as k_p; 0.05 deg of error then raises u by 33 V/s (reaches the
#    0.9 V breakaway level in ~30 ms), fast but not a relay.
#  - the velocities inside the rate-varying factors (4.6)-(4.10), hence alpha, in deg/s: theta_dot_max and
#    e_dot_min are printed in deg/s; and with alpha = 15 000 (rad/s)^2 the factor of (4.8) would be 1 to
#    within 1e-5 at any reachable speed (the integral could never reset and the modified law would wind up
#    like PI with k_i = 38 000), whereas in (deg/s)^2 a 14 deg/s velocity error leaks the integral at
#    196/(15000*T) = 6.5 /s (T = 2 ms): the "fast step response with almost no overshoot" of Fig. 4.22.
#  - k_a (4.12) in ms^2 (= 1e-6 s^2; angle in rad): integrating k_a*theta_dd_d is a velocity feedback of
#    gain k_i*k_a on the set-point velocity, which should be about the valve's inverse velocity gain
#    ((3 - 0.9) V / 14 deg/s = 8.6 V*s/rad). k_a = 150 ms^2 gives k_i*k_a = 5.7 V*s/rad; 150 s^2 would
#    give 5.7e6 V*s/rad (the output would jump to the rail on any braking).
# Every value is converted to SI (rad, rad/s, s) when loaded (hydro.control.gains). The output saturation
# u_sat of every set is the valves' input range, valve.u_max of the plant parameter file (thesis ch. 3:
# the control signals saturate at 3 V; src/hydro/plant/unimate.yaml), so it is not repeated here.

simulation:
  k_p: {value: 950.0, unit: V/rad, source: "thesis Figs. 4.5-4.44 captions"}
  k_i: {value: 38000.0, unit: V/(rad*s), source: "thesis Figs. 4.14-4.44 captions"}
  k_i_pi: {value: 6000.0, unit: V/(rad*s), source: "thesis Figs. 4.9-4.12 captions (best linear PI)"}
  k_t: {value: 650.0, unit: 1/s, source: "thesis Figs. 4.14-4.17 captions (tracking anti-wind-up gain)"}
  alpha_morse: {value: 0.01, unit: (deg/s)^2, source: "thesis Figs. 4.18-4.21 captions"}
  alpha: {value: 15000.0, unit: (deg/s)^2, source: "thesis Figs. 4.22-4.25 captions (fixed alpha of 4.8)"}
  alpha_max: {value: 15000.0, unit: (deg/s)^2, source: "thesis Figs. 4.26-4.44 captions"}
  theta_dot_max: {value: 14.0, unit: deg/s, source: "thesis Figs. 4.26-4.44 captions"}
  gamma: {value: 0.02, unit: "1", source: "assumed: thesis (4.9) says only 'a small constant'; alpha_min = 300 (deg/s)^2"}
  beta: {value: 50.0, unit: "1", source: "thesis text after (4.10), Fig. 4.36"}
  e_dot_min: {value: 0.15, unit: deg/s, source: "assumed: simulation value not printed; experiment value of thesis 4.2.8 (re-checked on the damped plant: 0.05/0.15/0.3 deg/s give NPI small-sine RMS 0.0138/0.0148/0.0152 deg, a 1/30-count difference; the thesis's value kept)"}
  u_lower: {value: 0.9, unit: V, source: "thesis Figs. 4.37-4.44 captions (U_lower = U_upper)"}
  u_upper: {value: 0.9, unit: V, source: "thesis Figs. 4.37-4.44 captions"}
  k_a: {value: 150.0, unit: ms^2, source: "thesis Figs. 4.41-4.44 captions; unit read as ms^2 (see header)"}
  u_min: {value: 0.09, unit: V, source: "thesis text before Fig. 4.31 (deadband compensation)"}
  u_0: {value: 0.9, unit: V, source: "thesis text before Fig. 4.31 (deadband compensation)"}

experiment:
  k_p: {value: 1200.0, unit: V/rad, source: "thesis 4.2.8"}
  k_i: {value: 11000.0, unit: V/(rad*s), source: "thesis 4.2.8"}
  k_i_pi: {value: 6000.0, unit: V/(rad*s), source: "assumed: not given for the experiments; simulation value"}
  k_t: {value: 650.0, unit: 1/s, source: "assumed: not given for the experiments; simulation value"}
  alpha_morse: {value: 0.01, unit: (deg/s)^2, source: "assumed: not given for the experiments; simulation value"}
  alpha: {value: 8000.0, unit: (deg/s)^2, source: "assumed: alpha_max of thesis 4.2.8"}
  alpha_max: {value: 8000.0, unit: (deg/s)^2, source: "thesis 4.2.8"}
  theta_dot_max: {value: 10.0, unit: deg/s, source: "thesis 4.2.8"}
  gamma: {value: 0.02, unit: "1", source: "assumed: as in the simulation set"}
  beta: {value: 50.0, unit: "1", source: "thesis text after (4.10)"}
  e_dot_min: {value: 0.15, unit: deg/s, source: "thesis 4.2.8"}
  u_lower: {value: 1.1, unit: V, source: "thesis 4.2.8"}
  u_upper: {value: 1.1, unit: V, source: "thesis 4.2.8"}
  k_a: {value: 150.0, unit: ms^2, source: "thesis 4.2.8; unit read as ms^2 (see header)"}
  u_min: {value: 0.09, unit: V, source: "assumed: simulation value"}
  u_0: {value: 1.1, unit: V, source: "assumed: U_lower of thesis 4.2.8"}

# Velocity estimate from encoder edges (hydro.control.velocity); the thesis does not say how it got theta_dot.
velocity_estimate:
  window: {value: 0.02, unit: s, source: "assumed: 10 control periods; at 14 deg/s spans 10 counts (10 % resolution), lag 10 ms. Re-checked on the damped plant: 0.01/0.02/0.04 s give NPI small-sine RMS 0.0148/0.0148/0.0142 deg (no gain worth the longer lag)"}

# Joint 3 (extension, prismatic; metres). The thesis gives no gains for it (ch. 4 tests joint 2 alone); these
# hold it in the studies and move it in the benchmark. Scaled from the simulation set: the same ratios
# k_i/k_p, alpha/theta_dot_max^2, e_dot_min/theta_dot_max, at a tuning speed of 0.1 m/s.
# Checked on the damped plant (main at 2765e910), 20 mm/s ramp and 2.5 mm 1 Hz sine: k_p = 1000/2000/4000/8000
# V/m give P-loop ramp ripple 0.015/0.052/0.18/1.4 mm (limit cycle from 4000 on; encoder count 0.105 mm) and
# NPI ramp max error 0.013/0.029/0.12/0.88 mm; 2000 kept (the sine tracks better at 4000, 0.17 vs 0.43 mm max,
# but at half the stability margin).
extension:
  k_p: {value: 2000.0, unit: V/m, source: "assumed: 0.9 V breakaway at 0.45 mm (4 encoder counts), 3 V at 1.5 mm"}
  k_i: {value: 80000.0, unit: V/(m*s), source: "assumed: k_i/k_p = 40 /s as 38000/950 of the simulation set"}
  k_i_pi: {value: 12600.0, unit: V/(m*s), source: "assumed: k_i_pi/k_p as 6000/950"}
  k_t: {value: 650.0, unit: 1/s, source: "assumed: as the simulation set"}
  alpha_morse: {value: 5.1e-7, unit: (m/s)^2, source: "assumed: alpha_morse/theta_dot_max^2 as 0.01/14^2"}
  alpha: {value: 0.765, unit: (m/s)^2, source: "assumed: alpha/theta_dot_max^2 as 15000/14^2"}
  alpha_max: {value: 0.765, unit: (m/s)^2, source: "assumed: as alpha"}
  theta_dot_max: {value: 0.1, unit: m/s, source: "assumed: tuning speed of the extension"}
  gamma: {value: 0.02, unit: "1", source: "assumed: as the simulation set"}
  beta: {value: 50.0, unit: "1", source: "thesis text after (4.10)"}
  e_dot_min: {value: 0.001, unit: m/s, source: "assumed: e_dot_min/theta_dot_max as 0.15/14"}
  u_lower: {value: 0.9, unit: V, source: "assumed: as joint 2 (same valve type)"}
  u_upper: {value: 0.9, unit: V, source: "assumed: as joint 2"}
  k_a: {value: 150.0, unit: ms^2, source: "assumed: as joint 2"}
  u_min: {value: 0.09, unit: V, source: "assumed: as joint 2"}
  u_0: {value: 0.9, unit: V, source: "assumed: as joint 2"}

# Joint 1 (waist). The thesis gives no gains for it (ch. 4 tests joint 2 alone). Tuned on the damped plant
# (main at 2765e910): NPI with k_p = 250/400/600/750/950 V/rad (k_i = 40 k_p) on a 2 deg/s ramp and a 0.75 deg
# 1 Hz sine. The P loop is stable at all five (0.002-0.006 deg detrended peak-to-peak on the ramp); the NPI's
# ramp error stays within one encoder count up to 750 (max 0.004 deg) and grows at 950 (0.026 deg, 0.048 deg
# peak-to-peak); the sine's RMS error falls from 0.068 deg (250) to 0.024 deg (750), 0.027 deg at 950.
# 750 V/rad is the best of them. Same ratios as the simulation set otherwise.
waist:
  k_p: {value: 750.0, unit: V/rad, source: "assumed: best of 250-950 V/rad under NPI on the damped plant (see the comment above)"}
  k_i: {value: 30000.0, unit: V/(rad*s), source: "assumed: k_i/k_p = 40 /s as 38000/950 of the simulation set"}
  k_i_pi: {value: 4740.0, unit: V/(rad*s), source: "assumed: k_i_pi/k_p as 6000/950"}
  k_t: {value: 650.0, unit: 1/s, source: "as the simulation set: thesis Figs. 4.14-4.17 captions (tracking anti-wind-up gain)"}
  alpha_morse: {value: 0.01, unit: (deg/s)^2, source: "as the simulation set: thesis Figs. 4.18-4.21 captions"}
  alpha: {value: 15000.0, unit: (deg/s)^2, source: "as the simulation set: thesis Figs. 4.22-4.25 captions (fixed alpha of 4.8)"}
  alpha_max: {value: 15000.0, unit: (deg/s)^2, source: "as the simulation set: thesis Figs. 4.26-4.44 captions"}
  theta_dot_max: {value: 14.0, unit: deg/s, source: "as the simulation set: thesis Figs. 4.26-4.44 captions"}
  gamma: {value: 0.02, unit: "1", source: "as the simulation set; assumed: thesis (4.9) says only 'a small constant'; alpha_min = 300 (deg/s)^2"}
  beta: {value: 50.0, unit: "1", source: "as the simulation set: thesis text after (4.10), Fig. 4.36"}
  e_dot_min: {value: 0.15, unit: deg/s, source: "as the simulation set; assumed: simulation value not printed; experiment value of thesis 4.2.8"}
  u_lower: {value: 0.9, unit: V, source: "as the simulation set: thesis Figs. 4.37-4.44 captions (U_lower = U_upper)"}
  u_upper: {value: 0.9, unit: V, source: "as the simulation set: thesis Figs. 4.37-4.44 captions"}
  k_a: {value: 150.0, unit: ms^2, source: "as the simulation set: thesis Figs. 4.41-4.44 captions; unit read as ms^2 (see header)"}
  u_min: {value: 0.09, unit: V, source: "as the simulation set: thesis text before Fig. 4.31 (deadband compensation)"}
  u_0: {value: 0.9, unit: V, source: "as the simulation set: thesis text before Fig. 4.31 (deadband compensation)"}
