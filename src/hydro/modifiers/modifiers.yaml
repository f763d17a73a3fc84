# Defaults of the force-reference modifiers (thesis ch. 5 simulation gains unless marked "assumed").
# Coordinates (docs/conventions.md): x along the force axis, x = -z of the base frame, positive DOWN into the plate;
# the benchmark plate is at x_e = 0.13 m. The thesis plots x positive UPWARD (its 5.5.2 remark), so its
# location values are mirrored about the plate here: "2 cm above the plate" is 0.15 m in the thesis and
# 0.11 m here.
# `location: true` marks a position along that axis in the simulator's frame (the scenario's start, its plate):
# on another driver it moves with the arm, by the arm's first sample less the scenario's start
# (hydro.modifiers.registry.relocated).
none:
  pre_amplify: {value: false, unit: "-", source: "thesis 4.3.2: plain PBIC; pre-amplification (K + k_e)/k_e is the option"}
  k_e_hat: {value: 70000.0, unit: N/m, source: "thesis 5.3.2 benchmark stiffness (used only when pre_amplify)"}
  target_stiffness: {value: 10000.0, unit: N/m, source: "assumed: docs/assumptions.md, K implied by f_2 = 173 N at 2 cm (5.20); the runner passes the filter's K"}
  x_ref: {value: null, unit: m, location: true, source: "assumed: null holds the position at switch-on"}
known_environment:
  x_e: {value: 0.13, unit: m, location: true, source: "thesis 5.3.2 benchmark plate location"}
  k_e: {value: 70000.0, unit: N/m, source: "thesis 5.3.2 benchmark stiffness"}
offline_identification:
  target_stiffness: {value: 10000.0, unit: N/m, source: "assumed: docs/assumptions.md; (5.21) with K = 10 000 N/m reproduces 69 365 N/m from 1047 - 173 N"}
  probe_depth: {value: 0.02, unit: m, source: "thesis 5.3.2: commanded 2 cm into the environment from touching", tune: {bounds: [0.005, 0.12], scale: linear, source: "assumed: the probe must end inside the plate: from 5 mm to a 7 cm gap plus 5 cm into a soft plate"}}
  x_ei: {value: null, unit: m, location: true, source: "assumed: null = reset position + probe_depth"}
  phase_duration: {value: 10.0, unit: s, source: "thesis 5.3.2 / Fig. 5.2: the set-point changed after 10 s"}
  average_window: {value: 5.0, unit: s, source: "assumed: mean over the last 5 s of each 10 s step, robust to ±10 N noise and spanning several periods of the ≈ 1 Hz stick-slip hunting on the benchmark plate (measured with hydro identify: a 1 s window biased k_hat_e by -2.5 %, 0.5 s by +7 %, 2 s and 5 s gave -0.5 %)"}
  identification_force: {value: null, unit: N, source: "assumed: null = the running f_r (thesis used f_r = 1000 N)"}
indirect_adaptive:
  gamma_1: {value: 2.0, unit: 1/(m^2 s), source: "thesis 5.4.3", tune: {bounds: [0.02, 200.0], scale: log, source: "thesis Figs 5.20/5.21 tried 0.01x and 100x the 2.0 of 5.4.3"}}
  gamma_2: {value: 1.0, unit: 1/s, source: "thesis 5.4.3", tune: {bounds: [0.01, 100.0], scale: log, source: "thesis Figs 5.22-5.25 tried 0 to 100; 0.01 (below the 0.025 of Fig. 5.23) keeps the log scale > 0"}}
  k_e_hat_0: {value: 35000.0, unit: N/m, source: "thesis 5.4.3"}
  x_e_hat_0: {value: 0.11, unit: m, location: true, source: "thesis 5.4.3: 0.15 m in its upward coordinate, 2 cm above the plate at 0.13 m"}
  k_e_bounds: {value: [1000.0, 1000000.0], unit: N/m, source: "assumed: very conservative (thesis 5.4.2 point 2); > 0 per (5.28)"}
  x_e_bounds: {value: [-0.5, 0.5], unit: m, location: true, source: "assumed: very conservative, covers the arm's reach below the base"}
direct_adaptive:
  omega_p: {value: 5.0e-5, unit: 1/N, source: "thesis 5.5.2", tune: {bounds: [5.0e-6, 5.0e-4], scale: log, source: "assumed: a decade either side of 5e-5 (Figs 5.34/5.35 tried +-20 %)"}}
  omega_v: {value: 1.0e-7, unit: s/N, source: "thesis 5.5.2; acts on v = rate_stiffness * xdot (the force rate of 5.60), see direct_adaptive.py", tune: {bounds: [1.0e-9, 1.0e-5], scale: log, source: "assumed: two decades either side of 1e-7 (Figs 5.36/5.37 tried 10x and 0.1x)"}}
  g_0: {value: 0.0, unit: m, source: "thesis 5.5.2 g(0) = 0, read as an offset from the start position (Figs 5.38/5.39 call the nominal 0.13 m)"}
  alpha_1: {value: 2.0, unit: m/s, source: "thesis 5.5.2", tune: {bounds: [0.02, 200.0], scale: log, source: "assumed: two decades either side of 2 (Figs 5.44/5.45 tried 10x and 0.1x)"}}
  alpha_2: {value: 1.0e-3, unit: m, source: "thesis 5.5.2", tune: {bounds: [1.0e-5, 10.0], scale: log, source: "thesis Figs 5.46/5.47 tried 1000x and 10000x the 1e-3 (1 and 10 m); 1e-5 two decades below"}}
  k_p_0: {value: 0.0, unit: m/N, source: "thesis 5.5.2", tune: {bounds: [0.0, 0.004], scale: linear, source: "thesis Figs 5.40/5.41 tried 0.002 and 0.004 m/N"}}
  beta_1: {value: 1.0e-5, unit: m/(N^2 s), source: "thesis 5.5.2", tune: {bounds: [1.0e-7, 1.0e-3], scale: log, source: "assumed: two decades either side of 1e-5 (Figs 5.48/5.49 tried 10x and 0.1x)"}}
  beta_2: {value: 1.0e-5, unit: m/N^2, source: "thesis 5.5.2", tune: {bounds: [1.0e-9, 1.0e-4], scale: log, source: "assumed: up to 10x the 1e-5 of 5.5.2; down to 1e-9, where k_p e = beta_2 omega_p e^3 before contact (e = 1000 N) is 0.05 mm instead of the 0.5 m that makes the thesis gains bounce from 7 cm"}}
  k_v_0: {value: 5.5e-5, unit: m s/N, source: "thesis 5.5.2; acts on v = rate_stiffness * xdot", tune: {bounds: [5.5e-6, 5.5e-4], scale: log, source: "assumed: a decade either side of 5.5e-5 (Figs 5.42/5.43 tried +-20 %)"}}
  lambda_1: {value: 2.0e-6, unit: m/N^2, source: "thesis 5.5.2; acts on v = rate_stiffness * xdot", tune: {bounds: [2.0e-8, 2.0e-4], scale: log, source: "assumed: two decades either side of 2e-6 (Figs 5.52/5.53 tried 10x and 0.1x)"}}
  lambda_2: {value: 1.2e-8, unit: m s/N^2, source: "thesis 5.5.2; acts on v = rate_stiffness * xdot", tune: {bounds: [1.2e-10, 1.2e-6], scale: log, source: "assumed: two decades either side of 1.2e-8 (Figs 5.54/5.55 tried 10x and 0.1x)"}}
  rate_stiffness: {value: 70000.0, unit: N/m, source: "assumed: (5.60) e_dot = -k_e xdot with the benchmark's k_e (5.5.2), on which the thesis tuned the gains and kept them on every plate; the only reading under which omega_v, k_v(0), lambda_1, lambda_2 reach the law (with xdot in m/s they change nothing: direct_adaptive.py)"}
  contact_only: {value: true, unit: "-", source: "thesis (5.40)-(5.42), (5.60): the law is derived on the contact model, so it adapts only in contact; of the readings measured it supports the most claims and keeps contact from 7 cm (docs/assumptions.md, \"Direct adaptive (5.61)\")"}
  contact_force: {value: 10.0, unit: N, source: "assumed: the +-10 N sensor noise of the experiments (3.1); above it the tool is on the plate"}
integral:
  gamma: {value: 7.0e-5, unit: m/(N s), source: "thesis 5.6.2", tune: {bounds: [1.0e-6, 1.0e-3], scale: log, source: "assumed: from below the 5e-6 of the experiments (5.6.3) to 1e-3, where a 1000 N error moves x_r at 1 m/s, about 3x the tool speed of the saturated arm (0.3 m/s)"}}
rate_varying_integral:
  varying_gain: {value: true, unit: "-", source: "thesis 5.6.4: \"the integral gain increases during the steady-state\": the factor of (5.70) on the increment, a gain varying with the rate; of the readings measured it supports the most claims (docs/assumptions.md, \"Rate-varying integral (5.70)\")"}
  velocity_scale: {value: 1.0, unit: "-", source: "assumed: xdot in m/s, the unit of the ch. 5 figures' positions per second (docs/assumptions.md, \"Rate-varying integral (5.70)\")"}
  alpha: {value: 0.08, unit: m^2/s^2, source: "thesis 5.6.4", tune: {bounds: [1.0e-4, 10.0], scale: log, source: "assumed: from (1 cm/s)^2, where the factor stops the integration at any motion, to 10 m^2/s^2 >> (0.3 m/s)^2, where it is the plain integral"}}
  gamma: {value: 7.0e-4, unit: m/(N s), source: "thesis 5.6.4", tune: {bounds: [1.0e-6, 1.0e-2], scale: log, source: "assumed: as for the integral law, up to 1e-2 (14x the thesis 7e-4) because the factor slows the sum while the tool moves"}}
