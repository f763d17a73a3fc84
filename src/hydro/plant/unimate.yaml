# Physical constants of the simulated Unimate MK-II 2000 (thesis ch. 3).
#
# Every entry is {value, unit, source}. SI units throughout (angles in rad); the source says either
# where the thesis gives the number ("thesis ...") or why the value was chosen ("assumed: ...").
# The thesis gives no masses, areas, volumes, bulk modulus, friction levels, k_sp or a2; those were
# chosen for this machine class and then checked against the calibration facts in docs/assumptions.md
# (joint 2 saturated speed 10–14 °/s at 3 V, breakaway ≈ 0.9–1.1 V, k_p = 950 V/rad loop stable and
# well damped); `hydro calibrate --json` measures the resulting figures.
# Joint numbering: joint_1 waist θ1, joint_2 shoulder θ2, joint_3 extension d3.

integrator:
  dt: {value: 2.0e-4, unit: s, source: "assumed: fixed step for the stiff pressure dynamics; 10 steps per 2 ms control period; ω·dt <= 0.11 for the fastest hydraulic mode (joint 3, ≈ 85 Hz) and the stiffest plate (140 kN/m), the orifice conductance is integrated implicitly; `hydro bench plant` reports the error against dt/10 (< 0.5 encoder count)"}

gravity:
  g: {value: 9.81, unit: m/s^2, source: "assumed: standard gravity along -z0 (docs/conventions.md: g = [0, 0, -9.81] m/s²)"}

geometry:
  a2: {value: 0.15, unit: m, source: "assumed: shoulder-to-boom offset (DH a_2); with d3 = 1.28 m it gives sqrt(a2² + d3²) = 1.289 m, i.e. 0.2° at joint 2 ≈ 4.5 mm at the tool (thesis force tests, docs/assumptions.md)"}
  d2: {value: 0.0, unit: m, source: "thesis Table 3.1 (d_2 = 0); kept for the Appendix's link-2 offset"}

# Link inertial parameters in link p's own DH frame; inertias about the link-frame ORIGIN and axes
# (Paul's pseudo-inertia (3.13) convention). Layout as hydro.plant.dynamics.LINK_FIELDS: m, x̄, ȳ, z̄, Ixx, Iyy, Izz, Ixy, Ixz, Iyz.
links:
  link_1:
    m:   {value: 120.0, unit: kg, source: "assumed: waist column and turret of a ~1.4 t industrial hydraulic arm (only its inertia about the vertical axis matters)"}
    x_bar: {value: 0.0, unit: m, source: "assumed: waist turret centred on the waist axis"}
    y_bar: {value: -0.25, unit: m, source: "assumed: turret centre of gravity 0.25 m above the shoulder axis (y1 points down)"}
    z_bar: {value: 0.0, unit: m, source: "assumed: turret symmetric about the shoulder plane"}
    Ixx: {value: 12.0, unit: kg*m^2, source: "assumed: turret as a 0.6 m block of 120 kg, about frame-1 origin"}
    Iyy: {value: 6.0, unit: kg*m^2, source: "assumed: turret about the waist axis (y1 is vertical)"}
    Izz: {value: 12.0, unit: kg*m^2, source: "assumed: turret as a 0.6 m block of 120 kg, about frame-1 origin"}
    Ixy: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric turret"}
    Ixz: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric turret"}
    Iyz: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric turret"}
  link_2:
    m:   {value: 40.0, unit: kg, source: "assumed: shoulder housing / boom guide rotating with θ2"}
    x_bar: {value: 0.10, unit: m, source: "assumed: guide centred between the boom axis and the shoulder axis (shoulder axis at x2 = a2)"}
    y_bar: {value: 0.0, unit: m, source: "assumed: symmetric guide"}
    z_bar: {value: 0.05, unit: m, source: "assumed: guide slightly forward of the shoulder"}
    Ixx: {value: 1.2, unit: kg*m^2, source: "assumed: 40 kg guide, 0.4 m long, about frame-2 origin"}
    Iyy: {value: 1.6, unit: kg*m^2, source: "assumed: 40 kg guide, 0.4 m long, about frame-2 origin"}
    Izz: {value: 0.8, unit: kg*m^2, source: "assumed: 40 kg guide about its long axis, offset from frame-2 origin"}
    Ixy: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric guide"}
    Ixz: {value: 0.2, unit: kg*m^2, source: "assumed: product m·x̄·z̄ of the offset guide"}
    Iyz: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric guide"}
  link_3:
    m:   {value: 45.0, unit: kg, source: "assumed: 35 kg boom tube 1.5 m long behind the tool plus 10 kg wrist/tool/force sensor at the tool"}
    x_bar: {value: 0.0, unit: m, source: "assumed: boom centred on its axis"}
    y_bar: {value: 0.0, unit: m, source: "assumed: boom centred on its axis"}
    z_bar: {value: -0.5833, unit: m, source: "assumed: (35 kg × -0.75 m + 10 kg × 0) / 45 kg, boom behind the tool (frame-3 origin at the tool)"}
    Ixx: {value: 26.35, unit: kg*m^2, source: "assumed: 35 kg × (1.5 m)²/3 + cross-section 0.1 kg·m², about the tool point"}
    Iyy: {value: 26.35, unit: kg*m^2, source: "assumed: 35 kg × (1.5 m)²/3 + cross-section 0.1 kg·m², about the tool point"}
    Izz: {value: 0.25, unit: kg*m^2, source: "assumed: 0.15 m square tube and wrist about the boom axis"}
    Ixy: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric boom"}
    Ixz: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric boom"}
    Iyz: {value: 0.0, unit: kg*m^2, source: "assumed: symmetric boom"}

supply:
  p_s: {value: 7.0e+6, unit: Pa, source: "thesis §3.1: constant-pressure source ≈ 7000 kPa"}
  p_r: {value: 0.0, unit: Pa, source: "thesis eq. 3.17/3.18 return (tank) pressure p_r; assumed ≈ 0 gauge (docs/assumptions.md)"}
  ripple_amplitude: {value: 0.0, unit: Pa, source: "thesis §3.1 gives ± 500 kPa; off by default so reproduction runs see the nominal supply"}
  ripple_frequency: {value: 20.0, unit: Hz, source: "assumed: pump ripple well below the valve bandwidth, only used when ripple_amplitude > 0"}

fluid:
  rho: {value: 870.0, unit: kg/m^3, source: "assumed: mineral hydraulic oil (ISO VG 32)"}
  beta: {value: 1.4e+9, unit: Pa, source: "assumed: effective bulk modulus of oil in rigid steel lines with manifold-mounted valves (typical 1.0–1.6 GPa); with 0.7 GPa the k_p = 950 V/rad loop limit-cycles on ramps"}
  laminar_dp: {value: 2.0e+5, unit: Pa, source: "assumed: orifice pressure drop below which flow is laminar (linear in Δp); removes the √Δp singularity of (3.17)/(3.18)"}

valve:
  r1: {value: 3.175e-3, unit: m, source: "thesis eq. 3.19: two holes r1 = 0.125 in"}
  r2: {value: 2.794e-3, unit: m, source: "thesis eq. 3.19: four holes r2 = 0.11 in"}
  k_sp: {value: 2.52e-4, unit: m/V, source: "assumed: spool gain (3.24) chosen so joint 2 saturates near 12 °/s at 3 V (calibration fact, docs/assumptions.md)"}
  overlap: {value: 2.268e-4, unit: m, source: "thesis §3.1: spool overlap deadband ≈ 6 % of the maximum spool stroke; sized to 0.9 V of command (thesis deadband compensation U_0 = 0.9 V, U_upper = 0.9 V), joint stiction adds the rest of the 0.9–1.1 V breakaway. Issue 15 sweep (scripts/friction_sweep.py): 1.1 V makes no law hunt; 1.5 V breaks the NPI's large sine (1.17° > 0.2°); Fig. 4.35's breakaway stays ≤ 0.664 s up to a 2.9 V deadband, not ≈ 0.84 s"}
  max_stroke: {value: 3.780e-3, unit: m, source: "assumed: mechanical spool stroke = overlap / 0.06 (thesis §3.1); the ±3 V command saturation uses only k_sp·u_max = 0.76 mm of it"}
  u_max: {value: 3.0, unit: V, source: "thesis §3.1: the control signals saturate at 3 V"}
  tau: {value: 0.0, unit: s, source: "thesis eq. 3.24: Moog valves are fast, lag (3.23) reduced to x_sp = k_sp·u; set > 0 to enable (3.23)"}
  C_d: {value: 0.61, unit: "1", source: "assumed: sharp-edged orifice discharge coefficient (Merritt 1967)"}

# Revolute joints use a linear actuator with a constant effective moment arm r (m): actuator stroke
# x = r·(q - q_min), joint torque τ = r·f_a. joint_3 is direct (r = 1, unit m/m).
joints:
  joint_1:
    moment_arm: {value: 0.11, unit: m, source: "assumed: effective moment arm of the waist actuator (rack-and-pinion pitch radius)"}
    area_a: {value: 7.854e-3, unit: m^2, source: "assumed: 100 mm bore (cap side), same actuator as joint 2"}
    area_b: {value: 6.597e-3, unit: m^2, source: "assumed: 100 mm bore with 40 mm rod (rod side)"}
    q_min: {value: -1.745, unit: rad, source: "assumed: waist range ± 100°"}
    q_max: {value: 1.745, unit: rad, source: "assumed: waist range ± 100°"}
    dead_volume_a: {value: 2.0e-5, unit: m^3, source: "assumed: volume between the manifold-mounted valve and the piston, cap side (V̄_i of 3.22 at x = 0)"}
    dead_volume_b: {value: 2.0e-5, unit: m^3, source: "assumed: volume between the manifold-mounted valve and the piston, rod side (V̄_o of 3.22 is this plus A_o·stroke)"}
    actuator_inertia: {value: 0.5, unit: kg*m^2, source: "assumed: piston, rod and pinion reflected to the waist axis (I_a of 3.11)"}
    static_friction: {value: 200.0, unit: N*m, source: "assumed: seal and bearing stiction, ~3 % of the 6.0 kN·m stall torque (as joint 2)"}
    coulomb_friction: {value: 100.0, unit: N*m, source: "assumed: half the static friction (stick-slip, as joint 2)"}
    viscous_friction: {value: 3500.0, unit: N*m*s/rad, source: "assumed: seal and bearing viscous friction (0.7 kN·m at 12 °/s, 12 % of stall) as joint 2"}
    stribeck_velocity: {value: 0.005, unit: rad/s, source: "assumed: Stribeck velocity (≈ 0.3 °/s) where friction falls from static to Coulomb"}
    leakage: {value: 0.0, unit: m^3/(s*Pa), source: "thesis eq. 3.21 neglects leakage; cross-piston laminar leakage coefficient, kept for studies"}
    encoder_resolution: {value: 4.886922e-4, unit: rad, source: "thesis §3.1: 0.028°"}
  joint_2:
    moment_arm: {value: 0.11, unit: m, source: "assumed: effective moment arm of the shoulder cylinder; stall torque 7 MPa × A_a × r = 6.0 kN·m holds gravity (≈ 0.33 kN·m) plus 4200 N at 1.29 m (3 cm into the 140 kN/m plate, thesis ch. 5)"}
    area_a: {value: 7.854e-3, unit: m^2, source: "assumed: 100 mm bore (cap side)"}
    area_b: {value: 6.597e-3, unit: m^2, source: "assumed: 100 mm bore with 40 mm rod (rod side)"}
    q_min: {value: -0.6, unit: rad, source: "assumed: shoulder range ± 34°"}
    q_max: {value: 0.6, unit: rad, source: "assumed: shoulder range ± 34°"}
    dead_volume_a: {value: 2.0e-5, unit: m^3, source: "assumed: volume between the manifold-mounted valve and the piston, cap side"}
    dead_volume_b: {value: 2.0e-5, unit: m^3, source: "assumed: volume between the manifold-mounted valve and the piston, rod side"}
    actuator_inertia: {value: 0.5, unit: kg*m^2, source: "assumed: piston and rod reflected to the shoulder axis"}
    static_friction: {value: 200.0, unit: N*m, source: "assumed: seal and bearing stiction, ~3 % of the 6.0 kN·m stall torque; with the 0.9 V overlap it puts breakaway (1 s hold) at ≈ 0.95 V (docs/assumptions.md: 0.9–1.1 V). Kept against ch. 4's stick-slip evidence (issue 15 item 3, scripts/friction_sweep.py at 018294e, docs/assumptions.md): the anti-wind-up and fixed-α laws hunt by more than one encoder count (thesis 4.2.3/4.2.5, Figs 4.14–4.23) only from ≈ 2200 N·m (11 ×), and in every such set the NPI hunts as much, its 0.05° is at the edge (0.048° at 2200/220 N·m) or lost (0.052° at 2300 and 2500 N·m), the modified law stops out-tracking Morse's on the small ramp and ch. 5 falls to 43 of 61 claims; the NPI's 0.2°/0.05° (thesis 4.2.8, 4.4), the stable k_p = 950 V/rad loop and ch. 5 win. Fig. 4.35's 0.84 s breakaway is out of reach of any static friction (0.446–0.548 s up to the ≈ 6.35 kN·m stall-plus-gravity; the law's command reaches the 3 V rail at 0.628 s)"}
    coulomb_friction: {value: 100.0, unit: N*m, source: "assumed: half the static friction (a stick-slip drop, thesis §3 and §4.2.3); measured: after the small step the k_i = 38000 anti-wind-up PI flickers by one encoder count (0.014° half peak-to-peak) and then holds still, it does not hunt. Coulomb 40 N·m (0.2 × static) changes no ch. 4 claim (issue 15 sweep, scripts/friction_sweep.py: hunting 0.014°, breakaway 0.446 s); the hunting of the sweep needs the static level (static_friction)"}
    viscous_friction: {value: 3500.0, unit: N*m*s/rad, source: "assumed: seal and bearing viscous friction (0.7 kN·m at 12 °/s, 12 % of stall); with the oil columns (≈ 52 Hz) it damps the hydraulic mode to ζ ≈ 0.14, which keeps the k_p = 950 V/rad P loop free of limit cycles on 2–10 °/s ramps (docs/assumptions.md: stable and well damped)"}
    stribeck_velocity: {value: 0.005, unit: rad/s, source: "assumed: Stribeck velocity (≈ 0.3 °/s); 0.001 and 0.02 rad/s change no ch. 4 claim (issue 15 sweep, scripts/friction_sweep.py: hunting 0.014°, breakaway 0.446/0.448 s)"}
    leakage: {value: 0.0, unit: m^3/(s*Pa), source: "thesis eq. 3.21 neglects leakage"}
    encoder_resolution: {value: 4.886922e-4, unit: rad, source: "thesis §3.1: 0.028°"}
  joint_3:
    moment_arm: {value: 1.0, unit: m/m, source: "assumed: prismatic joint, the cylinder drives d3 directly (unit transmission)"}
    area_a: {value: 1.963e-3, unit: m^2, source: "assumed: 50 mm bore (cap side)"}
    area_b: {value: 1.649e-3, unit: m^2, source: "assumed: 50 mm bore with 20 mm rod (rod side)"}
    q_min: {value: 0.90, unit: m, source: "assumed: boom extension range 0.90–1.66 m (0.76 m stroke), mid ≈ 1.28 m used in the force tests"}
    q_max: {value: 1.66, unit: m, source: "assumed: boom extension range 0.90–1.66 m"}
    dead_volume_a: {value: 2.0e-5, unit: m^3, source: "assumed: volume between the manifold-mounted valve and the piston, cap side"}
    dead_volume_b: {value: 2.0e-5, unit: m^3, source: "assumed: volume between the manifold-mounted valve and the piston, rod side"}
    actuator_inertia: {value: 3.0, unit: kg, source: "assumed: piston and rod mass moving with d3"}
    static_friction: {value: 400.0, unit: N, source: "assumed: boom guide and seal stiction"}
    coulomb_friction: {value: 200.0, unit: N, source: "assumed: half the static friction (as joints 1 and 2)"}
    viscous_friction: {value: 4000.0, unit: N*s/m, source: "assumed: guide and seal viscous friction (0.37 kN at 0.09 m/s), damping the ≈ 85 Hz oil-column mode of the boom"}
    stribeck_velocity: {value: 5.0e-4, unit: m/s, source: "assumed: Stribeck velocity (0.5 mm/s)"}
    leakage: {value: 0.0, unit: m^3/(s*Pa), source: "thesis eq. 3.21 neglects leakage"}
    encoder_resolution: {value: 1.05e-4, unit: m, source: "thesis §3.1: 0.105 mm"}

sensor:
  range: {value: 5000.0, unit: N, source: "thesis §3.1: 0–700 N on the real sensor; raised for simulation: the ch. 5 runs start 3 cm into the plate, 2100 N at 70 kN/m and 4200 N at 140 kN/m (docs/assumptions.md)"}
  noise: {value: 0.0, unit: N, source: "thesis §3.1: ± 10 N on the real robot (uniform amplitude); off for reproduction runs"}
  k_s: {value: 0.0, unit: N/m, source: "thesis eq. 3.14: sensor stiffness; 0 means a rigid sensor (f = contact force)"}
  c_s: {value: 0.0, unit: N*s/m, source: "thesis eq. 3.14: sensor damping; only used with k_s > 0"}
  velocity_filter_tau: {value: 0.01, unit: s, source: "assumed: the driver publishes the encoder-count derivative through a first-order filter (τ); 0 publishes the true velocity"}

plate:
  x_e: {value: 0.13, unit: m, source: "thesis ch. 5 benchmark: plate surface 0.13 m below the base origin (x = -z)"}
  k_e: {value: 70000.0, unit: N/m, source: "thesis ch. 5 benchmark stiffness"}
  c_e: {value: 0.0, unit: N*s/m, source: "thesis §3.5: pure stiffness environment"}
  m_e: {value: 0.0, unit: kg, source: "thesis §3.5: pure stiffness environment (m_e of 3.14b; needs k_s > 0 when used)"}
  normal: {value: [0.0, 0.0, 1.0], unit: "1", source: "thesis ch. 5 (eq. 5.1) horizontal plate; docs/conventions.md: outward normal +z0, the arm pushes down"}
