# Chapter 5 of the thesis: every result it states for a simulation, as a claim with the check that decides it
# (format and check kinds: hydro/studies/claims.py). Measured by `hydro study force` (claims.json) and by
# tests/studies/test_thesis_claims_ch5.py on the cases below.
#
# Coordinates (docs/conventions.md): x along the force axis, positive DOWN into the plate, plate at
# x_e = 0.13 m. The thesis plots x positive UP (its 5.3.2: x_ei = 0.11 m is "2 cm into the environment";
# 5.5.2 remark), so its location values are mirrored about the plate here: thesis 0.1446 m = 0.1154 m here.
#
# Tolerances: "regulated" is the study's 2 % of f_r target on the mean force of the final window (issue 5);
# a thesis number is matched within 2 % (forces, stiffnesses) or one joint-2 encoder count at the tool,
# 0.63 mm (locations); "insensitive" is an RMS force difference from the nominal run of at most 5 % of f_r
# (assumed: the thesis gives no number; 5 % is under the ±26–104 N stick-slip hunting of the stiff plates
# and far below the differences it calls sensitive); a trend ("slower", "overshoot") compares the case
# with the nominal run of the same sweep on the metric its words name: "sustained oscillations during the
# steady-state" and "hunting" are the final window's hunting amplitude; "oscillatory" / "induce oscillations"
# without "sustained" is the largest half peak-to-peak over 2 s windows of the second half of the run
# (oscillation_n: after the initial transient, wherever it appears).
#
# measured_miss: the claim does not hold on this plant as measured (commit named), the reason measured;
# its test is a strict expected failure.

# Cases: variants of scenarios/benchmark.yaml (1000 N, k_e = 70 000 N/m, touching, the thesis's gains,
# 20 s; the identification 30 s). Keys: modifier, k_e, start, f_r, parameters, form.
cases:
  offline: {modifier: offline_identification}
  known_c: {modifier: known_environment, form: c, parameters: {x_e: 0.1302, k_e: 69365.0}}
  known_a: {modifier: known_environment, form: a, parameters: {x_e: 0.1302, k_e: 69365.0}}
  indirect: {modifier: indirect_adaptive}
  indirect_7k: {modifier: indirect_adaptive, k_e: 7000.0}
  indirect_140k: {modifier: indirect_adaptive, k_e: 140000.0}
  indirect_gap: {modifier: indirect_adaptive, start: gap_7cm}
  indirect_pen: {modifier: indirect_adaptive, start: penetrated_3cm}
  indirect_ke_x10: {modifier: indirect_adaptive, parameters: {k_e_hat_0: 700000.0}}
  indirect_ke_x01: {modifier: indirect_adaptive, parameters: {k_e_hat_0: 7000.0}}
  indirect_xe_away: {modifier: indirect_adaptive, parameters: {x_e_hat_0: 0.03}}
  indirect_xe_beyond: {modifier: indirect_adaptive, parameters: {x_e_hat_0: 0.23}}
  indirect_g1_x001: {modifier: indirect_adaptive, parameters: {gamma_1: 0.02}}
  indirect_g1_x100: {modifier: indirect_adaptive, parameters: {gamma_1: 200.0}}
  indirect_g2_0: {modifier: indirect_adaptive, parameters: {gamma_2: 0.0}}
  indirect_g2_x0025: {modifier: indirect_adaptive, parameters: {gamma_2: 0.025}}
  indirect_g2_x40: {modifier: indirect_adaptive, parameters: {gamma_2: 40.0}}
  indirect_g2_x100: {modifier: indirect_adaptive, parameters: {gamma_2: 100.0}}
  direct: {modifier: direct_adaptive}
  direct_7k: {modifier: direct_adaptive, k_e: 7000.0}
  direct_140k: {modifier: direct_adaptive, k_e: 140000.0}
  direct_gap: {modifier: direct_adaptive, start: gap_7cm}
  direct_pen: {modifier: direct_adaptive, start: penetrated_3cm}
  direct_wp_x12: {modifier: direct_adaptive, parameters: {omega_p: 6.0e-5}}
  direct_wp_x08: {modifier: direct_adaptive, parameters: {omega_p: 4.0e-5}}
  direct_wv_x10: {modifier: direct_adaptive, parameters: {omega_v: 1.0e-6}}
  direct_wv_x01: {modifier: direct_adaptive, parameters: {omega_v: 1.0e-8}}
  direct_g0_far: {modifier: direct_adaptive, parameters: {g_0: -0.07}}
  direct_g0_into: {modifier: direct_adaptive, parameters: {g_0: 0.07}}
  direct_kp0_002: {modifier: direct_adaptive, parameters: {k_p_0: 0.002}}
  direct_kp0_004: {modifier: direct_adaptive, parameters: {k_p_0: 0.004}}
  direct_kv0_x12: {modifier: direct_adaptive, parameters: {k_v_0: 6.6e-5}}
  direct_kv0_x08: {modifier: direct_adaptive, parameters: {k_v_0: 4.4e-5}}
  direct_a1_x10: {modifier: direct_adaptive, parameters: {alpha_1: 20.0}}
  direct_a1_x01: {modifier: direct_adaptive, parameters: {alpha_1: 0.2}}
  direct_a2_x1000: {modifier: direct_adaptive, parameters: {alpha_2: 1.0}}
  direct_a2_x10000: {modifier: direct_adaptive, parameters: {alpha_2: 10.0}}
  direct_b1_x10: {modifier: direct_adaptive, parameters: {beta_1: 1.0e-4}}
  direct_b1_x01: {modifier: direct_adaptive, parameters: {beta_1: 1.0e-6}}
  direct_b2_x5: {modifier: direct_adaptive, parameters: {beta_2: 5.0e-5}}
  direct_b2_div5: {modifier: direct_adaptive, parameters: {beta_2: 2.0e-6}}
  direct_l1_x10: {modifier: direct_adaptive, parameters: {lambda_1: 2.0e-5}}
  direct_l1_x01: {modifier: direct_adaptive, parameters: {lambda_1: 2.0e-7}}
  direct_l2_x10: {modifier: direct_adaptive, parameters: {lambda_2: 1.2e-7}}
  direct_l2_x01: {modifier: direct_adaptive, parameters: {lambda_2: 1.2e-9}}
  integral: {modifier: integral}
  integral_7k: {modifier: integral, k_e: 7000.0}
  integral_140k: {modifier: integral, k_e: 140000.0}
  integral_gap: {modifier: integral, start: gap_7cm}
  integral_pen: {modifier: integral, start: penetrated_3cm}
  integral_x10: {modifier: integral, parameters: {gamma: 7.0e-4}}
  integral_x01: {modifier: integral, parameters: {gamma: 7.0e-6}}
  rv_integral: {modifier: rate_varying_integral}
  rv_integral_gap: {modifier: rate_varying_integral, start: gap_7cm}
  rv_integral_pen: {modifier: rate_varying_integral, start: penetrated_3cm}

# Thesis figures drawn by the force study (figures/fig_5_NN.png): figure → the cases on its panel (the
# first is the figure's own run; the others are drawn for comparison, dashed).
figures:
  "5.2": [offline]
  "5.3": [known_c, known_a]
  "5.4": [known_a, known_c]
  "5.10": [indirect]
  "5.12": [indirect_7k]
  "5.13": [indirect_140k]
  "5.14": [indirect_gap]
  "5.15": [indirect_pen]
  "5.16": [indirect_ke_x10, indirect]
  "5.17": [indirect_ke_x01, indirect]
  "5.18": [indirect_xe_away, indirect]
  "5.19": [indirect_xe_beyond, indirect]
  "5.20": [indirect_g1_x001, indirect]
  "5.21": [indirect_g1_x100, indirect]
  "5.22": [indirect_g2_0, indirect]
  "5.23": [indirect_g2_x0025, indirect]
  "5.24": [indirect_g2_x40, indirect]
  "5.25": [indirect_g2_x100, indirect]
  "5.29": [direct]
  "5.30": [direct_7k]
  "5.31": [direct_140k]
  "5.32": [direct_gap]
  "5.33": [direct_pen]
  "5.34": [direct_wp_x12, direct]
  "5.35": [direct_wp_x08, direct]
  "5.36": [direct_wv_x10, direct]
  "5.37": [direct_wv_x01, direct]
  "5.38": [direct_g0_far, direct]
  "5.39": [direct_g0_into, direct]
  "5.40": [direct_kp0_002, direct]
  "5.41": [direct_kp0_004, direct]
  "5.42": [direct_kv0_x12, direct]
  "5.43": [direct_kv0_x08, direct]
  "5.44": [direct_a1_x10, direct]
  "5.45": [direct_a1_x01, direct]
  "5.46": [direct_a2_x1000, direct]
  "5.47": [direct_a2_x10000, direct]
  "5.48": [direct_b1_x10, direct]
  "5.49": [direct_b1_x01, direct]
  "5.50": [direct_b2_x5, direct]
  "5.51": [direct_b2_div5, direct]
  "5.52": [direct_l1_x10, direct]
  "5.53": [direct_l1_x01, direct]
  "5.54": [direct_l2_x10, direct]
  "5.55": [direct_l2_x01, direct]
  "5.59": [integral]
  "5.60": [integral_7k]
  "5.61": [integral_140k]
  "5.62": [integral_gap]
  "5.63": [integral_pen]
  "5.64": [integral_x10, integral]
  "5.65": [integral_x01, integral]
  "5.69": [rv_integral]
  "5.70": [rv_integral_gap]
  "5.71": [rv_integral_pen]
  "5.72a": [rv_integral, integral]
  "5.72b": [rv_integral_gap, integral_gap]
  "5.72c": [rv_integral_pen, integral_pen]

claims:
  # --- 5.3.2 off-line identification ---------------------------------------------------------------------
  - id: c5.offline.f2
    study: force
    source: "5.3.2, Fig. 5.2"
    thesis: "The steady-state force was then measured as f_2 = 173 N"
    metric: "mean force over the last 5 s of the first 10 s step (f_r = 0, x_r = x̂_ei), within 2 %"
    check: {kind: within, case: offline, metric: f2_n, value: 173.0, rel_tolerance: 0.02}
  - id: c5.offline.f12
    study: force
    source: "5.3.2, Fig. 5.2"
    thesis: "The steady-state end-effector force reached f(f_r, δx_e) = f_1 + f_2 = 1047 N"
    metric: "mean force over the last 5 s of the second step (f_r = 1000 N), within 2 %"
    check: {kind: within, case: offline, metric: f12_n, value: 1047.0, rel_tolerance: 0.02}
  - id: c5.offline.xe
    study: force
    source: "5.3.2 (5.22)"
    thesis: "the environmental parameters were estimated as x̂_e = 0.1298 m"
    metric: "x̂_e, mirrored (0.1302 m here), within one encoder count at the tool (0.63 mm)"
    check: {kind: within, case: offline, metric: xe_hat_m, value: 0.1302, tolerance: 0.00063}
  - id: c5.offline.ke
    study: force
    source: "5.3.2 (5.21)"
    thesis: "k̂_e = 69365 N/m"
    metric: "k̂_e within 2 %"
    check: {kind: within, case: offline, metric: ke_hat_n_per_m, value: 69365.0, rel_tolerance: 0.02}
  - id: c5.fig5_3.regulates
    study: force
    source: "5.3.2, Fig. 5.3"
    thesis: "estimated environmental parameters ... used along with Eq. (5.7) ... (2.4c): the steady-state force was accurately regulated"
    metric: "|f_r − mean f| over the final window < 2 % of f_r"
    check: {kind: below, case: known_c, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_4.regulates
    study: force
    source: "5.3.2, Fig. 5.4"
    thesis: "Figure 5.4 shows the response for a different impedance model [model (2.4a)] ... the steady-state force was accurately regulated"
    metric: "|f_r − mean f| over the final window < 2 % of f_r"
    check: {kind: below, case: known_a, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_3_4.transients_differ
    study: force
    source: "5.3.2, Figs 5.3/5.4"
    thesis: "although the transient responses were different as expected"
    metric: "max |f(2.4c) − f(2.4a)| over the run ≥ 2 % of f_r"
    check: {kind: differ, case: known_c, reference: known_a, min_fraction: 0.02}

  # --- 5.4.3 indirect adaptive (on-line estimation) ------------------------------------------------------
  - id: c5.fig5_10.regulates
    study: force
    source: "5.4.3, Fig. 5.10"
    thesis: "Nevertheless, the end-effector force is regulated accurately"
    metric: "|f_r − mean f| over the final window < 2 % of f_r"
    check: {kind: below, case: indirect, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_11.xe
    study: force
    source: "5.4.3, Fig. 5.11"
    thesis: "the steady-state values of the estimated parameters are: x̂_e = 0.1446 m"
    metric: "final x̂_e, mirrored (0.1154 m here), within one encoder count at the tool (0.63 mm)"
    check: {kind: within, case: indirect, metric: xe_hat_m, value: 0.1154, tolerance: 0.00063}
  - id: c5.fig5_11.ke
    study: force
    source: "5.4.3, Fig. 5.11"
    thesis: "k̂_e = 34956 N/m"
    metric: "final k̂_e within 2 %"
    check: {kind: within, case: indirect, metric: ke_hat_n_per_m, value: 34956.0, rel_tolerance: 0.02}
  - id: c5.fig5_11.not_the_truth
    study: force
    source: "5.4.3, Fig. 5.11"
    thesis: "These estimations are obviously far away from the actual environmental parameters (x_e = 0.13 m and k_e = 70000 N/m)"
    metric: "final k̂_e more than 10 % from k_e (below 63 000 N/m)"
    check: {kind: below, case: indirect, metric: ke_hat_n_per_m, limit: 63000.0}
  - id: c5.fig5_10.reference
    study: force
    source: "5.4.3"
    thesis: "Given the estimates of the parameters, the reference position is determined as x_r = x̂_e + f_r/k̂_e = 0.1446 − 1000/34956 = 0.1160 m"
    metric: "final x_r, mirrored (0.1440 m here), within one encoder count at the tool (0.63 mm)"
    check: {kind: within, case: indirect, metric: final_x_r_m, value: 0.1440, tolerance: 0.00063}
  - id: c5.fig5_11.initial_estimates_matter
    study: force
    source: "5.4.3, Figs 5.11/5.16"
    thesis: "It was observed that these estimates are highly dependent on the values of the initial estimations"
    metric: "final k̂_e from k̂_e(0) = 10 k_e more than 10 % above the nominal run's final k̂_e"
    check: {kind: compare, case: indirect_ke_x10, other: indirect, metric: ke_hat_n_per_m, op: ">", factor: 1.1}
  - id: c5.fig5_12.regulates
    study: force
    source: "5.4.3, Fig. 5.12"
    thesis: "Both tests produced good force regulating performances (low stiffness, 7000 N/m)"
    metric: "|f_r − mean f| < 2 % of f_r on 7 000 N/m"
    check: {kind: below, case: indirect_7k, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_13.regulates
    study: force
    source: "5.4.3, Fig. 5.13"
    thesis: "Both tests produced good force regulating performances (high stiffness, 140000 N/m)"
    metric: "|f_r − mean f| < 2 % of f_r on 140 000 N/m"
    check: {kind: below, case: indirect_140k, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_12.slow
    study: force
    source: "5.4.3, Fig. 5.12"
    thesis: "The slow response for the low stiffness test ... quite expected"
    metric: "rise time (first f ≥ 0.9 f_r) on 7 000 N/m later than on the 70 000 N/m benchmark"
    check: {kind: compare, case: indirect_7k, other: indirect, metric: rise_time_s, op: ">"}
  - id: c5.fig5_13.hunting
    study: force
    source: "5.4.3, Fig. 5.13"
    thesis: "hunting for the high stiffness environment ... the results exhibit an overshoot and some sustained oscillations"
    metric: "on 140 000 N/m: overshoot > 2 % of f_r and hunting (half peak-to-peak, final window) > 2 % of f_r"
    check:
      kind: all
      checks:
        - {kind: above, case: indirect_140k, metric: overshoot_n, limit_fraction: 0.02}
        - {kind: above, case: indirect_140k, metric: hunting_amplitude_n, limit_fraction: 0.02}
  - id: c5.fig5_12_13.stiffness_trend
    study: force
    source: "5.4.3, Figs 5.10/5.12/5.13"
    thesis: "It is seen that an increase in environmental stiffness increases the undamped natural frequency of the system and decreases the damping ratio"
    metric: "overshoot grows with the stiffness: 7 000 < 70 000 < 140 000 N/m"
    check:
      kind: all
      checks:
        - {kind: compare, case: indirect, other: indirect_7k, metric: overshoot_n, op: ">"}
        - {kind: compare, case: indirect_140k, other: indirect, metric: overshoot_n, op: ">"}
  - id: c5.fig5_14.stable_contact
    study: force
    source: "5.4.3, Fig. 5.14"
    thesis: "Figure 5.14 illustrates a stable contact (end-effector initially 7 cm away)"
    metric: "force never returns to 0 after the first contact"
    check: {kind: is, case: indirect_gap, metric: loses_contact, value: false}
  - id: c5.fig5_14.saturation
    study: force
    source: "5.4.3, Fig. 5.14"
    thesis: "even though the control signal shows saturation at the start of the motion, meaning that the end-effector approaches the environment with full speed"
    metric: "joint-2 valve command saturated for more than 10 % of the first second"
    check: {kind: above, case: indirect_gap, metric: saturated_fraction_1s, limit: 0.1}
  - id: c5.fig5_16.delay
    study: force
    source: "5.4.3, Fig. 5.16"
    thesis: "an over-estimation of initial environmental stiffness ... can produce a delay in establishing contact"
    metric: "rise time with k̂_e(0) = 10 k_e later than nominal"
    check: {kind: compare, case: indirect_ke_x10, other: indirect, metric: rise_time_s, op: ">"}
  - id: c5.fig5_17.overshoot
    study: force
    source: "5.4.3, Fig. 5.17"
    thesis: "under-estimating the environmental stiffness may cause the position reference to penetrate ... giving rise to an overshoot"
    metric: "overshoot with k̂_e(0) = 0.1 k_e larger than nominal"
    check: {kind: compare, case: indirect_ke_x01, other: indirect, metric: overshoot_n, op: ">"}
  - id: c5.fig5_16_17.overestimate
    study: force
    source: "5.4.3, Figs 5.16/5.17"
    thesis: "if a large overshoot is to be avoided, environment stiffness should initially be over-estimated rather than under-estimated"
    metric: "overshoot with k̂_e(0) = 10 k_e smaller than with 0.1 k_e"
    check: {kind: compare, case: indirect_ke_x10, other: indirect_ke_x01, metric: overshoot_n, op: "<"}
  - id: c5.fig5_18.delay
    study: force
    source: "5.4.3, Fig. 5.18"
    thesis: "If the environmental location is initially estimated as being far away ... this introduces a delay in the force response"
    metric: "rise time with x̂_e(0) 10 cm away later than nominal"
    check: {kind: compare, case: indirect_xe_away, other: indirect, metric: rise_time_s, op: ">"}
  - id: c5.fig5_19.overshoot
    study: force
    source: "5.4.3, Fig. 5.19"
    thesis: "if the environment location is initially estimated to be deep within ... this may cause a large overshoot"
    metric: "overshoot with x̂_e(0) 10 cm beyond larger than nominal"
    check: {kind: compare, case: indirect_xe_beyond, other: indirect, metric: overshoot_n, op: ">"}
  - id: c5.fig5_20_21.gamma1_insensitive
    study: force
    source: "5.4.3, Figs 5.20/5.21"
    thesis: "the controller is rather insensitive to the variation of this parameter (γ1 × 0.01, × 100)"
    metric: "RMS force difference from nominal ≤ 5 % of f_r for both"
    check: {kind: insensitive, cases: [indirect_g1_x001, indirect_g1_x100], reference: indirect, limit_fraction: 0.05}
  - id: c5.fig5_22.gamma2_zero
    study: force
    source: "5.4.3, Fig. 5.22"
    thesis: "even eliminating this gain, i.e., γ2 = 0, has no significant effect on the performance"
    metric: "no significant effect on the run, on the transient or on the steady state: RMS force difference from nominal ≤ 5 % of f_r, overshoot within 5 % of f_r of the nominal's, and still regulated (|f_r − mean f| < 2 % of f_r)"
    check:
      kind: all
      checks:
        - {kind: insensitive, cases: [indirect_g2_0], reference: indirect, limit_fraction: 0.05}
        - {kind: close, case: indirect_g2_0, other: indirect, metric: overshoot_n, limit_fraction: 0.05}
        - {kind: below, case: indirect_g2_0, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
    measured_miss: "measured at 712be0d: with γ2 = 0 the run stays within 41.8 N RMS of the nominal and the transient changes little (overshoot 0.9 N vs 46.3 N), but the steady state does not regulate: the final window's mean force is 20.2 N short (2.02 % of f_r, the study's bound 2 %), as x̂_e then adapts only through the integral term and has not converged in 20 s; the 20 s RMS averaged that steady error away"
  - id: c5.fig5_24.gamma2_x40
    study: force
    source: "5.4.3, Figs 5.23/5.24"
    thesis: "increasing γ2, though still rather insensitive (see Fig. 5.24)"
    metric: "for γ2 × 0.025 and × 40, on the run, the transient and the steady state: RMS force difference from nominal ≤ 5 % of f_r, overshoot within 5 % of f_r of the nominal's, and still regulated (|f_r − mean f| < 2 % of f_r)"
    check:
      kind: all
      checks:
        - {kind: insensitive, cases: [indirect_g2_x0025, indirect_g2_x40], reference: indirect, limit_fraction: 0.05}
        - {kind: close, case: indirect_g2_x0025, other: indirect, metric: overshoot_n, limit_fraction: 0.05}
        - {kind: close, case: indirect_g2_x40, other: indirect, metric: overshoot_n, limit_fraction: 0.05}
        - {kind: below, case: indirect_g2_x0025, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
        - {kind: below, case: indirect_g2_x40, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
    measured_miss: "measured at 712be0d: RMS 35.2 N (γ2 × 0.025) and 31.7 N (× 40) from the nominal, and both regulate (12.0 N and 0.1 N), but γ2 × 40 overshoots by 435.4 N against the nominal's 46.3 N: the proportional term γ2 moves x̂_e, and with it x_r, at once during the first contact; the 20 s RMS hid a transient nine times the nominal's"
  - id: c5.fig5_25.gamma2_oscillates
    study: force
    source: "5.4.3, Fig. 5.25"
    thesis: "may lead to sustained oscillations during the steady-state case (γ2 × 100)"
    metric: "hunting with γ2 × 100 more than twice the nominal's and above 2 % of f_r"
    check:
      kind: all
      checks:
        - {kind: compare, case: indirect_g2_x100, other: indirect, metric: hunting_amplitude_n, op: ">", factor: 2.0}
        - {kind: above, case: indirect_g2_x100, metric: hunting_amplitude_n, limit_fraction: 0.02}
    measured_miss: "measured at 4fc0f47: with γ2 = 100 the final-window hunting is 9.8 N against 31.6 N nominal (no oscillation in any 2 s window after 2 s either); the nominal already hunts by one joint-2 encoder count (0.63 mm at the tool, 44 N on this plate) and the faster x̂_e adaptation of a large γ2 damps that stick-slip hunting instead of sustaining an oscillation; γ2 = 100 only raises the transient peak (1363 N)"

  # --- 5.5.2 direct adaptive -----------------------------------------------------------------------------
  - id: c5.fig5_29.regulates
    study: force
    source: "5.5.2, Fig. 5.29"
    thesis: "which provided the best possible performance for the benchmark test. Figure 5.29 shows the response"
    metric: "|f_r − mean f| < 2 % of f_r"
    check: {kind: below, case: direct, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_32.stable_contact
    study: force
    source: "5.5.2, Fig. 5.32"
    thesis: "Figure 5.32 illustrates a stable contact in spite of a non-zero approach velocity (initially ≈ 7 cm away)"
    metric: "force never returns to 0 after the first contact"
    check: {kind: is, case: direct_gap, metric: loses_contact, value: false}
  - id: c5.fig5_33.smooth
    study: force
    source: "5.5.2, Fig. 5.33"
    thesis: "Figure 5.33 shows a smooth transition to a 1000N desired force without losing contact (≈ 3 cm into the surface)"
    metric: "force never 0, and |f_r − mean f| < 2 % of f_r"
    check:
      kind: all
      checks:
        - {kind: is, case: direct_pen, metric: loses_contact, value: false}
        - {kind: below, case: direct_pen, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_34.faster
    study: force
    source: "5.5.2, Fig. 5.34"
    thesis: "Increasing ω_p increases the speed of response and may cause an overshoot"
    metric: "rise time with ω_p × 1.2 earlier than nominal"
    check: {kind: compare, case: direct_wp_x12, other: direct, metric: rise_time_s, op: "<"}
  - id: c5.fig5_35.slower
    study: force
    source: "5.5.2, Fig. 5.35"
    thesis: "decreasing it, on the other hand, slows the response"
    metric: "rise time with ω_p × 0.8 later than nominal"
    check: {kind: compare, case: direct_wp_x08, other: direct, metric: rise_time_s, op: ">"}
  - id: c5.fig5_36_37.omega_v_damping
    study: force
    source: "5.5.2, Figs 5.36/5.37"
    thesis: "ω_v acts more or less like the gain of a derivative controller. It actually affects the damping ratio of the system response"
    metric: "a derivative gain damps, visibly: overshoot with ω_v × 10 smaller than with ω_v × 0.1 by more than 2 % of f_r"
    check: {kind: compare, case: direct_wv_x10, other: direct_wv_x01, metric: overshoot_n, op: "<", margin_fraction: 0.02}
    measured_miss: "measured at 712be0d: overshoot 62.1 N with ω_v × 10 and 44.0 N with × 0.1 (nominal 42.0 N): a larger ω_v raises the overshoot instead of damping it, in every reading of (5.61) that lets ω_v act (from the first tick 40.9 vs 22.7 N; with ẋ read positive up 3153 vs 2056 N; with ẋ in m/s ω_v changes nothing, 139.1 vs 139.1 N: docs/assumptions.md, \"Direct adaptive (5.61)\"); ω_v enters only through q = ω_p·e − ω_v·v, and q·v also drives k_v(t) = k_v(0) − λ1∫q·v dt − λ2·q·v, so a larger ω_v changes the adaptation rather than adding derivative action"
  - id: c5.fig5_38.slower
    study: force
    source: "5.5.2, Fig. 5.38"
    thesis: "Increasing g(0) initially moves the end-effector farther from the environment ... This may cause a slower response"
    metric: "rise time with g(0) 7 cm above later than nominal"
    check: {kind: compare, case: direct_g0_far, other: direct, metric: rise_time_s, op: ">"}
  - id: c5.fig5_39.overshoot
    study: force
    source: "5.5.2, Fig. 5.39"
    thesis: "an overshoot may be inevitable when g(0) is chosen to be small"
    metric: "overshoot with g(0) 7 cm into the plate larger than nominal"
    check: {kind: compare, case: direct_g0_into, other: direct, metric: overshoot_n, op: ">"}
  - id: c5.fig5_40.oscillatory
    study: force
    source: "5.5.2, Fig. 5.40"
    thesis: "A large value for k_p(t), as expected, causes an oscillatory output (position reference) and therefore an oscillatory force response"
    metric: "oscillation (largest half peak-to-peak over 2 s, second half of the run) with k_p(0) = 0.002 larger than nominal and above 2 % of f_r"
    check:
      kind: all
      checks:
        - {kind: compare, case: direct_kp0_002, other: direct, metric: oscillation_n, op: ">"}
        - {kind: above, case: direct_kp0_002, metric: oscillation_n, limit_fraction: 0.02}
  - id: c5.fig5_41.larger_overshoot
    study: force
    source: "5.5.2, Fig. 5.41"
    thesis: "The higher the value of k_p(t), the higher the frequency of the oscillations and the larger the overshoot"
    metric: "overshoot with k_p(0) = 0.004 larger than with 0.002"
    check: {kind: compare, case: direct_kp0_004, other: direct_kp0_002, metric: overshoot_n, op: ">"}
  - id: c5.fig5_41.higher_frequency
    study: force
    source: "5.5.2, Figs 5.40/5.41"
    thesis: "The higher the value of k_p(t), the higher the frequency of the oscillations"
    metric: "oscillation frequency of f (mean crossings, second half of the run) with k_p(0) = 0.004 above that with 0.002"
    check: {kind: compare, case: direct_kp0_004, other: direct_kp0_002, metric: oscillation_hz, op: ">"}
    measured_miss: "measured at 712be0d: with k_p(0) = 0.002 and 0.004 the force oscillates at 7.50 and 7.45 Hz in the second half of the run (overshoots 987 N and 1071 N): the bounce cycle of the arm on the plate, set by the saturated valve, not by k_p(t); only the literal reading of (5.61) (ẋ in m/s, from the first tick) gives 1.45 vs 1.35 Hz, and it bounces 26 times from 7 cm (docs/assumptions.md, \"Direct adaptive (5.61)\")"
  - id: c5.fig5_42_43.k_v_damping
    study: force
    source: "5.5.2, Figs 5.42/5.43"
    thesis: "k_v(0) essentially changes the velocity feedback term of the controller and therefore mainly influences the damping of the response"
    metric: "more velocity feedback damps, visibly: overshoot with k_v(0) × 1.2 smaller than with × 0.8 by more than 2 % of f_r"
    check: {kind: compare, case: direct_kv0_x12, other: direct_kv0_x08, metric: overshoot_n, op: "<", margin_fraction: 0.02}
    measured_miss: "measured at 712be0d: overshoot 45.0 N with k_v(0) × 1.2 and 42.2 N with × 0.8 (nominal 42.0 N): more velocity feedback raises the overshoot a little instead of lowering it, as in every reading that lets k_v act (from the first tick 44.6 vs 20.9 N; with ẋ in m/s k_v(0)·ẋ is 16 µm at 0.3 m/s and nothing changes, 139.0 vs 139.1 N); by the law's numbers k_v(t) loses λ1·q·k_ė·Δx ≈ 2e-6 × 0.025 × 70 000 × 0.014 ≈ 5e-5 (≈ k_v(0)) over the 1.4 cm press into the plate, so the velocity feedback has adapted away by the time of the peak"
  - id: c5.fig5_44.alpha1_oscillates
    study: force
    source: "5.5.2, Figs 5.44/5.45"
    thesis: "increasing α1 tends to induce oscillations"
    metric: "oscillation (largest half peak-to-peak over 2 s, second half of the run) with α1 × 10 larger than nominal"
    check: {kind: compare, case: direct_a1_x10, other: direct, metric: oscillation_n, op: ">"}
  - id: c5.fig5_46_47.alpha2_insensitive
    study: force
    source: "5.5.2, Figs 5.46/5.47"
    thesis: "the response has no significant sensitivity to this parameter ... α2 increased up to 10000 times"
    metric: "RMS force difference from nominal ≤ 5 % of f_r for α2 × 1000 and × 10 000"
    check: {kind: insensitive, cases: [direct_a2_x1000, direct_a2_x10000], reference: direct, limit_fraction: 0.05}
    measured_miss: "measured at 712be0d: α2 × 1000 moves the force trace by 12.1 N RMS (insensitive), but α2 × 10 000 by 200 N RMS: α2·q = 10 m × 0.05 = 0.5 m of reference at e = 1000 N on the first contact, as large as the k_p·e term; no reading of (5.61) makes it insensitive (94–1167 N RMS: docs/assumptions.md, \"Direct adaptive (5.61)\")"
  - id: c5.fig5_48_49.beta1_insensitive
    study: force
    source: "5.5.2, Figs 5.48/5.49"
    thesis: "the response is not sensitive to β1"
    metric: "RMS force difference from nominal ≤ 5 % of f_r for β1 × 10 and × 0.1"
    check: {kind: insensitive, cases: [direct_b1_x10, direct_b1_x01], reference: direct, limit_fraction: 0.05}
  - id: c5.fig5_50.beta2_overshoot
    study: force
    source: "5.5.2, Fig. 5.50"
    thesis: "Increasing β2 by a factor of five caused a noticeable overshoot"
    metric: "overshoot with β2 × 5 larger than nominal by more than 2 % of f_r"
    check: {kind: compare, case: direct_b2_x5, other: direct, metric: overshoot_n, op: ">", margin_fraction: 0.02}
  - id: c5.fig5_51.beta2_slow
    study: force
    source: "5.5.2, Fig. 5.51"
    thesis: "decreasing it by a factor of five produced a significantly slowed response"
    metric: "\"significantly\" as a factor: rise time with β2 / 5 at least 1.5 × the nominal's (the plain \"slows\" of Fig. 5.35 takes any delay)"
    check: {kind: compare, case: direct_b2_div5, other: direct, metric: rise_time_s, op: ">", factor: 1.5}
    measured_miss: "measured at 712be0d: rise time 0.438 s with β2 / 5 against 0.404 s nominal (+8 %, not the 1.5 × a \"significantly slowed\" response is read as): the impedance filter's own f_r term carries most of the rise (x_d = x_r + e/K), β2 shapes only the e³ term of k_p·e; reading ẋ in m/s gives 0.19 vs 0.08 s but loses the velocity gains (docs/assumptions.md, \"Direct adaptive (5.61)\")"
  - id: c5.fig5_52_55.lambda1_over_lambda2
    study: force
    source: "5.5.2, Figs 5.52–5.55"
    thesis: "more care should be taken in choosing λ1 than in choosing λ2"
    metric: "largest RMS force difference from nominal of λ1 × 10, × 0.1 exceeds that of λ2 × 10, × 0.1"
    check: {kind: more_sensitive, cases: [direct_l1_x10, direct_l1_x01], than: [direct_l2_x10, direct_l2_x01], reference: direct}

  # --- 5.6.2 integral ------------------------------------------------------------------------------------
  - id: c5.fig5_59.regulates
    study: force
    source: "5.6.2, Fig. 5.59"
    thesis: "As is seen, this simple method can regulate the force properly"
    metric: "|f_r − mean f| < 2 % of f_r"
    check: {kind: below, case: integral, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_59.slow
    study: force
    source: "5.6.2, Fig. 5.59"
    thesis: "the integral gain has to be kept small to avoid overshoot. This may result in a slow response as seen in Fig. 5.59"
    metric: "rise time later than the indirect adaptive benchmark's (Fig. 5.10)"
    check: {kind: compare, case: integral, other: indirect, metric: rise_time_s, op: ">"}
  - id: c5.fig5_62.overshoot
    study: force
    source: "5.6.2, Fig. 5.62"
    thesis: "the controller system keeps integrating a large force error until the end-effector comes into contact ... This causes an overshoot"
    metric: "the mechanism: the overshoot from 7 cm away exceeds the touching start's by more than 2 % of f_r (the error integrated during the approach adds it), and is above 2 % of f_r"
    check:
      kind: all
      checks:
        - {kind: above, case: integral_gap, metric: overshoot_n, limit_fraction: 0.02}
        - {kind: compare, case: integral_gap, other: integral, metric: overshoot_n, op: ">", margin_fraction: 0.02}
    measured_miss: "measured at 712be0d: from 7 cm away the overshoot is 33.9 N against 44.8 N from touching: the approach adds none. Contact comes at 0.93 s, when the integral has moved x_r by Γ·e·t ≈ 7e-5 × 1000 × 0.93 ≈ 6.5 cm, less than the 7 cm it starts above the plate, so the wound-up reference arrives still above the surface and the impedance filter's f_r term (x_d = x_r + e/K) carries the press; the mechanism the thesis names needs an integral that runs ahead of the tool"
  - id: c5.fig5_64.overshoot
    study: force
    source: "5.6.2, Fig. 5.64"
    thesis: "Figure 5.64 exhibits a large overshoot and a very oscillatory response (Γ × 10)"
    metric: "overshoot with Γ × 10 larger than nominal by more than 2 % of f_r"
    check: {kind: compare, case: integral_x10, other: integral, metric: overshoot_n, op: ">", margin_fraction: 0.02}
  - id: c5.fig5_64.oscillatory
    study: force
    source: "5.6.2, Fig. 5.64"
    thesis: "a very oscillatory response as expected from an integral controller with high integral gain"
    metric: "oscillation (largest half peak-to-peak over 2 s, second half of the run) with Γ × 10 above the nominal's by more than the plate's own hunting band (one joint-2 encoder count at the tool, 0.63 mm × 70 000 N/m = 44 N), and above 2 % of f_r"
    check:
      kind: all
      checks:
        - {kind: compare, case: integral_x10, other: integral, metric: oscillation_n, op: ">", margin: 44.1}
        - {kind: above, case: integral_x10, metric: oscillation_n, limit_fraction: 0.02}
    measured_miss: "measured at 712be0d: the largest 2 s half peak-to-peak of the second half is 32.7 N with Γ × 10 against 29.9 N nominal: 2.8 N more, within the plate's own hunting band (one joint-2 encoder count at the tool, 44 N on 70 000 N/m); Γ × 10 overshoots (the claim c5.fig5_64.overshoot holds) but settles to the same stick-slip hunting"
  - id: c5.fig5_65.slow
    study: force
    source: "5.6.2, Fig. 5.65"
    thesis: "A very small integral gain, on the other hand, leads to a very slow response (Γ × 0.1)"
    metric: "rise time with Γ × 0.1 later than nominal"
    check: {kind: compare, case: integral_x01, other: integral, metric: rise_time_s, op: ">"}

  # --- 5.6.4 rate-varying integral -----------------------------------------------------------------------
  - id: c5.fig5_69.regulates
    study: force
    source: "5.6.4, Fig. 5.69"
    thesis: "The controller parameters were α = 0.08 and Γ = 7 × 10^-4, which produced the best response"
    metric: "|f_r − mean f| < 2 % of f_r"
    check: {kind: below, case: rv_integral, metric: steady_state_error_n, abs: true, limit_fraction: 0.02}
  - id: c5.fig5_72a.improves
    study: force
    source: "5.6.4, Fig. 5.72(a)"
    thesis: "This comparison shows some improvement over the original integral method (benchmark test)"
    metric: "integral of |f_r − f| over the run smaller than the plain integral's"
    check: {kind: compare, case: rv_integral, other: integral, metric: iae_ns, op: "<"}
    measured_miss: "measured at 712be0d: ∫|f_r − f| dt 612.9 N·s (rate-varying, Γ = 7e-4, α = 0.08, the factor α/(α + ẋ²) on the increment) vs 293.3 N·s (plain, Γ = 7e-5): on the plate ẋ² ≪ α, the factor is ≈ 1 and the law is the plain integral at 10 × its gain, which rings (final-window hunting 32.5 N vs 8.5 N; Fig. 5.64 calls Γ × 10 very oscillatory); (5.70) as printed, the factor on the whole sum every tick, gives 303.5 N·s and ends 8.8 N short (docs/assumptions.md, \"Rate-varying integral (5.70)\")"
  - id: c5.fig5_72b.improves
    study: force
    source: "5.6.4, Fig. 5.72(b)"
    thesis: "some improvement over the original integral method (initially 7 cm away)"
    metric: "integral of |f_r − f| over the run smaller than the plain integral's"
    check: {kind: compare, case: rv_integral_gap, other: integral_gap, metric: iae_ns, op: "<"}
    measured_miss: "measured at 712be0d: from 7 cm away ∫|f_r − f| dt 1297 N·s (rate-varying, factor on the increment) vs 1241 N·s (plain): the factor slows the sum only during the approach, and on the plate the 10 × gain rings; (5.70) as printed gives 3701 N·s and ends 149 N short (the factor ≈ 0.5 at 0.28 m/s halves the sum every tick)"
  - id: c5.fig5_72c.improves
    study: force
    source: "5.6.4, Fig. 5.72(c)"
    thesis: "some improvement over the original integral method (initially 3 cm into the surface)"
    metric: "integral of |f_r − f| over the run smaller than the plain integral's"
    check: {kind: compare, case: rv_integral_pen, other: integral_pen, metric: iae_ns, op: "<"}
    measured_miss: "measured at 712be0d: from 3 cm into the plate ∫|f_r − f| dt 648 N·s (rate-varying, factor on the increment) vs 391 N·s (plain): the 10 × gain rings on the plate; (5.70) as printed gives 577 N·s"
  - id: c5.summary.rv_not_better_than_indirect
    study: force
    source: "5.7"
    thesis: "Further modification to this simple method, using the concept of rate-varying integration, improved the transient responses. However, the final results did not show any improvement over the indirect adaptive scheme"
    metric: "integral of |f_r − f| of the rate-varying integral not below the indirect adaptive scheme's (benchmark)"
    check: {kind: compare, case: rv_integral, other: indirect, metric: iae_ns, op: ">"}
  - id: c5.summary.integral_poor_transient
    study: force
    source: "5.7"
    thesis: "An integral based position-reference modification method ... was simple and produced results with poor transient responses"
    metric: "integral of |f_r − f| of the integral scheme above the indirect adaptive scheme's (benchmark)"
    check: {kind: compare, case: integral, other: indirect, metric: iae_ns, op: ">"}
    measured_miss: "measured at 4fc0f47: ∫|f_r − f| dt of the plain integral 293 N·s vs 296 N·s for the indirect adaptive scheme on the benchmark (rise 0.35 s vs 0.15 s, overshoot 45 N vs 46 N): the impedance filter's own proportional path (x_d = x_r + e_f/K, 10 cm at e_f = 1000 N with K = 10 kN/m, assumed) carries the transient, so the integral's small Γ does not make it poor"
  - id: c5.summary.direct_sensitive
    study: force
    source: "5.7"
    thesis: "The controller contained eleven parameters and was found to be very sensitive to some of the parameters"
    metric: "some gain change of Figs 5.34–5.55 moves the force trace by more than 10 % of f_r RMS"
    check:
      kind: sensitive
      reference: direct
      limit_fraction: 0.10
      cases: [direct_wp_x12, direct_wp_x08, direct_wv_x10, direct_wv_x01, direct_g0_far, direct_g0_into, direct_kp0_002, direct_kp0_004, direct_kv0_x12, direct_kv0_x08, direct_a1_x10, direct_a1_x01, direct_a2_x1000, direct_a2_x10000, direct_b1_x10, direct_b1_x01, direct_b2_x5, direct_b2_div5, direct_l1_x10, direct_l1_x01, direct_l2_x10, direct_l2_x01]
  - id: c5.fig5_72.hunting
    study: force
    source: "5.6.4, Fig. 5.72"
    thesis: "due to the nonlinearity involved in the modified method and the fact that the integral gain increases during the steady-state, the responses exhibit hunting phenomenon"
    metric: "hunting of the rate-varying integral larger than the plain integral's on the benchmark"
    check: {kind: compare, case: rv_integral, other: integral, metric: hunting_amplitude_n, op: ">"}
