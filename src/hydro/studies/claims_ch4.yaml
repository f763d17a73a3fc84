# Chapter 4 of the thesis: the results it states for its simulations of the positioner (4.2, joint 2) and
# of position-based impedance control (4.3), as claims with the checks that decide them (format and check
# kinds: hydro/studies/claims.py). Measured by `hydro study position` and `hydro study impedance`
# (claims.json) and by tests/studies/test_position_targets.py and tests/studies/test_thesis_claims_ch4.py.
#
# Position cases are "<law>:<input>" of the position study (inputs: large/small_step_ramp, large/small_sine),
# plus "npi_without_k_a:<sine>" (the law of Figs 4.37–4.40: NPI with k_a = 0) and "fig_4_35:cosine".
# Tolerances: one joint-2 encoder count (0.028°) where the thesis speaks of hunting or of an improvement one
# can see (a hunting amplitude is half the peak-to-peak of the encoder reading, a multiple of half a count,
# 0.0140000003°: "more than one count" is read as > 0.0281 and "at most one count" as < 0.0281, so that a
# ±1-count flicker is not hunting by the 5e-10° that the plant's 4.886922e-4 rad lies above 0.028°); the
# thesis's own numbers (0.05°, 0.2°, "an order of magnitude"); the impedance study's 10 % of the target's
# figures (issue 5).
#
# measured_miss: the claim does not hold on this plant as measured (commit named), the reason measured;
# its test is a strict expected failure.

claims:
  # --- 4.2 the positioner ---------------------------------------------------------------------------------
  - id: c4.p.lags_ramp
    study: position
    source: "4.2.1, Figs 4.5–4.8"
    thesis: "the P-controller has a lag following the commanded tracking set-point"
    metric: "RMS ramp error of P more than twice the NPI's (large step + ramp)"
    check: {kind: ranking, text: "P lags the ramp"}
  - id: c4.p.fails_small_sine
    study: position
    source: "4.2.1, Fig. 4.8"
    thesis: "the effects of stiction and valve deadband are most apparent in the complete failure to track the fine sine wave pattern"
    metric: "RMS error of P on the small sine ≥ half the set-point's RMS"
    check: {kind: ranking, text: "P fails the small sine"}
  - id: c4.pi.tracks_ramp_better
    study: position
    source: "4.2.2, Figs 4.9/4.10"
    thesis: "The PI-controller improved the steady-state error and performed much better in tracking a ramp"
    metric: "RMS ramp error of PI less than half of P's (large step + ramp)"
    check: {kind: compare, case: "pi:large_step_ramp", other: "p:large_step_ramp", metric: rms_tracking_error_deg, op: "<", factor: 0.5}
  - id: c4.pi.overshoot
    study: position
    source: "4.2.2/4.2.3, Fig. 4.9"
    thesis: "It, however, had large overshoots in regulation due to the integral wind-up"
    metric: "PI overshoot of the large step > 0.2°"
    check: {kind: ranking, text: "PI overshoots the large step"}
  - id: c4.aw.removes_overshoot
    study: position
    source: "4.2.3, Figs 4.14/4.15"
    thesis: "Aström's anti-wind-up integral allowed a sixfold higher integral gain and removed the overshoot problem"
    metric: "anti-wind-up overshoot of the large step < half of PI's"
    check: {kind: ranking, text: "anti-wind-up removes that overshoot"}
  - id: c4.aw.hunting
    study: position
    source: "4.2.3, Figs 4.14/4.15"
    thesis: "The slight oscillations about the set-point in steady-state (also called hunting) is due to high integral gain combined with the joint stick-slip friction"
    metric: "anti-wind-up hunting after the small step (half peak-to-peak, regulation window) > one encoder count (0.028°)"
    check: {kind: above, case: "pi_antiwindup:small_step_ramp", metric: hunting_amplitude_deg, limit: 0.0281}
    measured_miss: "measured at 018294e (small step cut at 11 s): the anti-wind-up law's hunting after the small step is 0.014°, half an encoder count, like every law's: the simulated joint does not stick and slip around the set-point. In the friction sweep of issue 15 item 3 (scripts/friction_sweep.py, docs/assumptions.md) it hunts more than one count only from ≈ 2200 N·m of joint-2 static friction (37 % of the 6.0 kN·m stall torque; 200 N·m packaged), erratically (0.056°, 0.028°, 0.042° at static 2200, 2100, 2300 N·m with Coulomb = static/10), and in all 12 such sets the modified law stops tracking the small ramp better than Morse's (c4.mrv.tracks_small, holding today); at 2200/220 N·m the NPI hunts 0.042° itself and regulates to 0.048° (bound 0.05°), and 8 ch. 5 claims that hold today stop holding (43 of 61 hold, under the 80 % bar); at 2500/250 N·m the NPI's 0.05° (0.052°) and the k_p = 950 V/rad probe (0.094° > 0.084°) fail too. The NPI targets and k_p stability win; the friction stays (unimate.yaml, joint_2.static_friction)"
  - id: c4.rv.regulates_large
    study: position
    source: "4.2.4, Figs 4.18/4.19"
    thesis: "This approach, therefore, works well for regulating"
    metric: "rate-varying steady-state error after the large step ≤ 0.05° and at least one encoder count (0.028°) below P's, the law the thesis calls poor at regulating (4.2.2)"
    check: {kind: ranking, text: "Morse's rate-varying integral regulates well (large_step_ramp"}
    measured_miss: "measured at 5f8060b (large step cut at 11 s): steady-state error 0.032° for Morse's rate-varying law and 0.032° for P: within the NPI's 0.05°, but no better than the law the thesis calls poor at regulating (4.2.2); P regulates the large step as well here (the plant's packaged stiction does not stall it: docs/assumptions.md, \"Friction against ch. 4's stick-slip evidence\"); on the small step the rate-varying law is 0.028° better (0.020° vs 0.048°: c4.rv.regulates_small holds)"
  - id: c4.rv.regulates_small
    study: position
    source: "4.2.4, Figs 4.18/4.19"
    thesis: "This approach, therefore, works well for regulating"
    metric: "rate-varying steady-state error after the small step ≤ 0.05° and at least one encoder count (0.028°) below P's, the law the thesis calls poor at regulating (4.2.2)"
    check: {kind: ranking, text: "Morse's rate-varying integral regulates well (small_step_ramp"}
  - id: c4.rv.no_hunting
    study: position
    source: "4.2.4, Figs 4.18/4.19"
    thesis: "Figs. 4.18 and 4.19 show no sign of stiction or hunting due to stick-slip friction"
    metric: "rate-varying hunting after the small step ≤ one encoder count (0.028°)"
    check: {kind: below, case: "rate_varying:small_step_ramp", metric: hunting_amplitude_deg, limit: 0.0281}
  - id: c4.rv.tracks_like_p_large
    study: position
    source: "4.2.4, Figs 4.18–4.21"
    thesis: "the integrator failed to perform well during the trajectory tracking test, being no better than straight P-control"
    metric: "rate-varying RMS ramp error ≥ 0.8 × P's (large step + ramp)"
    check: {kind: ranking, text: "… but tracks the ramp no better than P (large_step_ramp"}
  - id: c4.rv.tracks_like_p_small
    study: position
    source: "4.2.4, Figs 4.18–4.21"
    thesis: "the integrator failed to perform well during the trajectory tracking test, being no better than straight P-control"
    metric: "rate-varying RMS ramp error ≥ 0.8 × P's (small step + ramp)"
    check: {kind: ranking, text: "… but tracks the ramp no better than P (small_step_ramp"}
  - id: c4.mrv.tracks_large
    study: position
    source: "4.2.5, Figs 4.22–4.25"
    thesis: "Figs. 4.22 to 4.25 show the superior capability of the modified method in tracking the set-point"
    metric: "modified-law RMS ramp error < half of Morse's (large step + ramp)"
    check: {kind: ranking, text: "the modified law tracks the ramp (large_step_ramp"}
  - id: c4.mrv.tracks_small
    study: position
    source: "4.2.5, Figs 4.22–4.25"
    thesis: "Figs. 4.22 to 4.25 show the superior capability of the modified method in tracking the set-point"
    metric: "modified-law RMS ramp error < half of Morse's (small step + ramp)"
    check: {kind: ranking, text: "the modified law tracks the ramp (small_step_ramp"}
  - id: c4.mrv.no_overshoot
    study: position
    source: "4.2.5, Figs 4.22/4.23"
    thesis: "Figs. 4.22 and 4.23 show a fast step response with almost no overshoot"
    metric: "overshoot of the fixed-α modified law on the large step < 0.2°"
    check: {kind: ranking, text: "the modified law (4.8, fixed α) steps with almost no overshoot"}
    measured_miss: "measured at 2765e910 and again at 018294e: the fixed-α modified law overshoots the large step by 2.44° (small step 0.62°): at the ~11 °/s saturated return speed α/(α + ė²) = 15000/15121 leaks the integral at only ~4 /s while the 10° error accumulates (wind-up); α(θ̇_d) of (4.9) removes it (0.028°). Not friction: it fails under every set of the friction sweep of issue 15 item 3 (scripts/friction_sweep.py, docs/assumptions.md)"
  - id: c4.mrv_alpha.less_hunting
    study: position
    source: "4.2.5, Figs 4.22–4.27"
    thesis: "the larger α incorporated in modified method leads to a stronger integral during the steady-state which leads to hunting due to stick-slip friction ... this modification reduces the hunting effect seen in the steady state portions of Figs. 4.22 and 4.23"
    metric: "small step: the fixed-α law hunts (> one count) and α(θ̇_d) less"
    check: {kind: ranking, text: "α tied to the set-point velocity (4.9) reduces"}
    measured_miss: "measured at 018294e: the fixed-α law does not hunt after the small step (0.014°, a one-count flicker, the same as with α(θ̇_d)). In the friction sweep of issue 15 item 3 (scripts/friction_sweep.py, docs/assumptions.md) the fixed-α law hunts more than one count in 10 of 37 sets, all from 2200 N·m of static friction, where the NPI regulates to 0.048–0.064° (bound 0.05°), and α(θ̇_d) hunts as much in 8 of them (0.042° both at static 2200 / Coulomb 220 N·m, 0.056° both at 4000/400); it hunts less only at 3000/300 N·m (Stribeck 0.005 or 0.02 rad/s: 0.042° vs 0.056°), where the NPI regulates to 0.056° and the k_p = 950 V/rad probe shows 0.10°"
  - id: c4.dbc.bang_bang
    study: position
    source: "4.2.6, Fig. 4.31"
    thesis: "Rapid bang-bang action occurred in the augmentation signal when tracking the small diminishing sine wave pattern"
    metric: "jumps of u > 1 V per second on the small sine ≥ 2 × the NPI's"
    check: {kind: ranking, text: "conventional deadband compensation switches bang-bang"}
  - id: c4.fig4_35.breakaway
    study: position
    source: "4.2.6, Fig. 4.35"
    thesis: "the first second of tracking a θ_d(t) = 0.1 − 0.1 cos(t) function ... (static friction broken at t ≈ 0.84 s)"
    metric: "first time the true joint-2 angle moved 0.001° under the modified law with α(θ̇_d), θ_d in degrees; within ±0.1 s of 0.84 s"
    check: {kind: within, case: "fig_4_35:cosine", metric: breakaway_s, value: 0.84, tolerance: 0.1}
    measured_miss: "measured at 018294e: following θ_d = 0.1 − 0.1 cos t (degrees) under the modified law with α(θ̇_d), joint 2 first moves (0.001°) at 0.446 s, not ≈ 0.84 s. No friction or deadband reaches the window (scripts/friction_sweep.py): with joint 2 held, the law's command (k_p = 950 V/rad, k_i = 38 000 V/(rad·s)) passes 0.9 V at 0.412 s and reaches the 3 V rail at 0.628 s, and an open valve builds the chamber pressure in tens of ms; breakaway comes at 0.468/0.498/0.522/0.548 s with static friction 1000/3000/5000/6300 N·m (from 6400 N·m, above the stall torque plus gravity, the joint never moves) and at 0.522/0.572/0.614/0.664 s with a 1.5/2.0/2.5/2.9 V valve deadband. 0.84 s needs an integral slower than this law's with the gains as gains.yaml reads them, or another law (the thesis does not name the one of Fig. 4.35)"
  - id: c4.fig4_37_40.augmentation
    study: position
    source: "4.2.6, Figs 4.37–4.40"
    thesis: "Inspection of the simulation results (see Figs. 4.37 to 4.40) shows the superior trajectory tracking abilities obtained by augmenting the controller with this method"
    metric: "RMS error on the small sine of the augmented law (NPI with k_a = 0) below the modified law's with α(θ̇_d) by at least one encoder count (0.028°), the file's rule for an improvement one can see"
    check: {kind: compare, case: "npi_without_k_a:small_sine", other: "modified_rate_varying_alpha:small_sine", metric: rms_tracking_error_deg, op: "<", margin: 0.028}
    measured_miss: "measured at 712be0d (small sine cut at 6 s): RMS error on the small sine 0.01503° with the augmentation (NPI, k_a = 0) against 0.01553° without it (the modified law with α(θ̇_d)): 0.0005°, 1/56 of an encoder count; both follow the small sine to about half a count, so the augmentation's improvement is not one that can be seen"
  - id: c4.fig4_44.k_a
    study: position
    source: "4.2.7, Figs 4.40/4.44"
    thesis: "Fig. 4.44 gives the most striking illustration of the improvement in set-point tracking. The manipulator can now follow the sine wave closely"
    metric: "max tracking error on the small sine with k_a = 150 below the law without k_a by more than one encoder count (0.028°)"
    check: {kind: compare, case: "npi:small_sine", other: "npi_without_k_a:small_sine", metric: max_tracking_error_deg, op: "<", margin: 0.028}
    measured_miss: "measured at 018294e (small sine cut at 6 s): max tracking error 0.0472° with k_a = 150 ms² and 0.0480° without k_a — no visible effect; on this plant the NPI without k_a already follows the small sine within two counts, so there is no overshoot for (4.12) to remove. In the friction sweep of issue 15 item 3 (scripts/friction_sweep.py, docs/assumptions.md) the braking term's gain grows with the stiction but stays under one count: 0.026° at static 2500 / Coulomb 1250 N·m (NPI regulation 0.036°), 0.0279° at 2500/250 N·m with a 1.1 V deadband, where the NPI regulates to 0.056°"
  - id: c4.npi.best_small_sine
    study: position
    source: "4.2.7/4.4, Fig. 4.44"
    thesis: "Three nonlinear modifications to a conventional linear PI controller ... increased its high-frequency low-amplitude tracking capability"
    metric: "NPI has the lowest RMS error of every law on the small sine"
    check: {kind: ranking, text: "NPI follows the small sine best"}
    measured_miss: "measured at 018294e (small sine cut at 6 s): RMS error deadband_comp 0.0097°, deadband_hysteresis 0.0097°, NPI 0.0148° (uniform quantisation alone gives 0.028°/√12 = 0.008°); it stays so with a 5 ms valve lag (3.23) (0.0095° vs 0.015°, at 2765e910) and with a 1.1 V valve deadband against the 0.9 V compensation (0.010° vs 0.017°): the compensator's bang-bang switching (11.7 jumps/s vs NPI 0) costs no accuracy here. In the friction sweep of issue 15 item 3 (scripts/friction_sweep.py, docs/assumptions.md) the NPI is best on the small sine only from 2200 N·m of static friction (7 of 37 sets), and each of those sets loses claims that hold today (the NPI's 0.05° regulation or the augmentation of Figs 4.37–4.40 among them)"
  - id: c4.npi.order_of_magnitude
    study: position
    source: "4.4"
    thesis: "Three nonlinear modifications to a conventional linear PI controller ... increased its high-frequency low-amplitude tracking capability by an order of magnitude"
    metric: "RMS error on the small sine: PI's at least 10 × the NPI's"
    check: {kind: compare, case: "pi:small_sine", other: "npi:small_sine", metric: rms_tracking_error_deg, op: ">", factor: 10.0}
    measured_miss: "measured at 018294e (small sine cut at 6 s): RMS error on the small sine PI 0.046°, NPI 0.0148°: 3.1 ×, not 10 ×; PI follows the small sine far better here than in the thesis's Fig. 4.12 (the plant's stiction does not stall it). More stiction narrows the gap rather than widening it (the friction sweep of issue 15 item 3 (scripts/friction_sweep.py, docs/assumptions.md)): 2.0 × at static 2500 / Coulomb 250 N·m, 1.3 × at 4000/400 N·m — the NPI's error grows faster than PI's"
  - id: c4.npi.regulates_large
    study: position
    source: "4.2.8/4.4"
    thesis: "regulate static trajectories to within two encoder resolutions (~0.05°)"
    metric: "NPI steady-state error after the large step ≤ 0.05°"
    check: {kind: below, case: "npi:large_step_ramp", metric: steady_state_error_deg, limit: 0.0501}
  - id: c4.npi.regulates_small
    study: position
    source: "4.2.8/4.4"
    thesis: "regulate static trajectories to within two encoder resolutions (~0.05°)"
    metric: "NPI steady-state error after the small step ≤ 0.05°"
    check: {kind: below, case: "npi:small_step_ramp", metric: steady_state_error_deg, limit: 0.0501}
  - id: c4.npi.tracks_large_ramp
    study: position
    source: "4.2.8/4.4"
    thesis: "the resultant controller was able to accurately track position trajectories down to seven encoder resolutions of error (~0.2°)"
    metric: "NPI max tracking error on the large step + ramp ≤ 0.2°"
    check: {kind: below, case: "npi:large_step_ramp", metric: max_tracking_error_deg, limit: 0.2001}
  - id: c4.npi.tracks_small_ramp
    study: position
    source: "4.2.8/4.4"
    thesis: "accurately track position trajectories down to seven encoder resolutions of error (~0.2°)"
    metric: "NPI max tracking error on the small step + ramp ≤ 0.2°"
    check: {kind: below, case: "npi:small_step_ramp", metric: max_tracking_error_deg, limit: 0.2001}
  - id: c4.npi.tracks_large_sine
    study: position
    source: "4.2.8/4.4"
    thesis: "accurately track position trajectories down to seven encoder resolutions of error (~0.2°)"
    metric: "NPI max tracking error on the large sine (while its peak-to-peak exceeds 0.2°) ≤ 0.2°"
    check: {kind: below, case: "npi:large_sine", metric: max_tracking_error_deg, limit: 0.2001}
  - id: c4.npi.tracks_small_sine
    study: position
    source: "4.2.8/4.4"
    thesis: "accurately track position trajectories down to seven encoder resolutions of error (~0.2°)"
    metric: "NPI max tracking error on the small sine (while its peak-to-peak exceeds 0.2°) ≤ 0.2°"
    check: {kind: below, case: "npi:small_sine", metric: max_tracking_error_deg, limit: 0.2001}

  # --- 4.3 impedance control --------------------------------------------------------------------------------
  - id: c4.fig4_52.overshoot
    study: impedance
    source: "4.3.1, Fig. 4.52"
    thesis: "the impedance controller successfully replaces the existing manipulator dynamics with the specified under-damped target impedance"
    metric: "apparent overshoot of the tool within 10 % of the target's (ζ = 0.3)"
    check: {kind: below, case: free_space_step, metric: overshoot_error, limit: 0.10}
  - id: c4.fig4_52.period
    study: impedance
    source: "4.3.1, Fig. 4.52"
    thesis: "the impedance controller successfully replaces the existing manipulator dynamics with the specified under-damped target impedance"
    metric: "apparent damped period within 10 % of the target's"
    check: {kind: below, case: free_space_step, metric: period_error, limit: 0.10}
  - id: c4.free_space.critically_damped
    study: impedance
    source: "4.3.1"
    thesis: "It was observed (although not shown here) that the dynamics of the manipulator are successfully replaced by those of the critically damped ... target impedances as well"
    metric: "ζ = 1: RMS difference of the tool's displacement from the target's own response ≤ 10 % of the final displacement"
    check: {kind: below, case: free_space_step_zeta_1, metric: response_rms_error, limit: 0.10}
  - id: c4.free_space.over_damped
    study: impedance
    source: "4.3.1"
    thesis: "... and over-damped target impedances as well"
    metric: "ζ = 2: RMS difference of the tool's displacement from the target's own response ≤ 10 % of the final displacement"
    check: {kind: below, case: free_space_step_zeta_2, metric: response_rms_error, limit: 0.10}
  - id: c4.eq4_15.steady_state
    study: impedance
    source: "4.3.2 (4.15), Fig. 4.54"
    thesis: "According to the above transfer function, the steady-state value of the actual force is f_ss = k_e/(K + k_e)·f_r"
    metric: "150 N step on 7 200 N/m, no pre-amplification: final force within 10 % of (4.15)"
    check: {kind: below, case: regulation_step, metric: error_vs_4_15, abs: true, limit: 0.10}
  - id: c4.eq4_15.pre_amplified
    study: impedance
    source: "4.3.2, Fig. 4.54"
    thesis: "we need to pre-amplify the desired force by a factor of (K + k_e)/k_e in order to have no steady-state error"
    metric: "pre-amplified 150 N step: final force within 2 % of 150 N"
    check: {kind: within, case: regulation_step_preamplified, metric: final_force_1s_n, value: 150.0, rel_tolerance: 0.02}
  - id: c4.eq4_14.tracking
    study: impedance
    source: "4.3.2 (4.14), Fig. 4.55"
    thesis: "The closed-loop transfer function of this system is F/F_r = (m_e s² + c_e s + k_e)/((M + m_e)s² + (C + c_e)s + (K + k_e)) ... Figures 4.54 and 4.55 show simulation and experimental results of typical force regulation/tracking with reference force readjustment"
    metric: "150 ± 100 N at 0.1 Hz on 7 200 N/m, pre-amplified: gain of f/f_r (sine fit, last two periods) within 10 % of (4.14)'s with m_e = c_e = 0"
    check: {kind: below, case: tracking_sine, metric: gain_error_vs_4_14, abs: true, limit: 0.10}
