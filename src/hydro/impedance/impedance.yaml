# Target impedances of the thesis's studies (M [kg], zeta [-] or C [N s/m], K [N/m]; per axis or one value
# for all three base-frame axes). "form" is the target impedance form, (2.4a) "a", (2.4b) "b", (2.4c) "c".
targets:
  free_space:
    form: {value: b, unit: "-", source: "thesis 4.1: (2.4b) is the form of the ch. 4.3 tests"}
    M: {value: 125.0, unit: kg, source: "thesis Fig. 4.52"}
    zeta: {value: 0.3, unit: "-", source: "thesis Fig. 4.52"}
    K: {value: 500.0, unit: N/m, source: "thesis Fig. 4.52"}
  force_tracking:
    form: {value: b, unit: "-", source: "thesis 4.1: (2.4b) is the form of the ch. 4.3 tests"}
    M: {value: 500.0, unit: kg, source: "thesis 4.3.2"}
    zeta: {value: 1.2, unit: "-", source: "thesis 4.3.2"}
    K: {value: 50000.0, unit: N/m, source: "thesis 4.3.2"}
  interrupted_circle:
    form: {value: b, unit: "-", source: "thesis 4.1: (2.4b) is the form of the ch. 4.3 tests"}
    M: {value: 50.0, unit: kg, source: "thesis 4.3.3"}
    zeta: {value: 1.0, unit: "-", source: "thesis 4.3.3"}
    K: {value: 1000.0, unit: N/m, source: "thesis 4.3.3"}
  force_regulation:
    form: {value: c, unit: "-", source: "thesis 5.3.2: identification and (5.7) regulation with (2.4c); per-modifier forms below"}
    M: {value: 500.0, unit: kg, source: "assumed: thesis gives no M in ch. 5; same mass as its 4.3.2 force test"}
    C: {value: 12649.11, unit: N s/m, source: "assumed: (5.15) C = 2 zeta sqrt(M (K + k_e)) with zeta = 1 on the 70 000 N/m benchmark (thesis asks for high damping)"}
    K: {value: 10000.0, unit: N/m, source: "assumed: docs/assumptions.md, implied by f_2 = 173 N at 2 cm and k_hat_e = 69 365 N/m (5.20)/(5.21)"}
# Target impedance form used with each force-reference modifier in the ch. 5 study.
regulation_forms:
  none: {value: b, unit: "-", source: "thesis 4.3.2: plain PBIC tests use (2.4b)"}
  known_environment: {value: c, unit: "-", source: "thesis Fig. 5.3 (2.4c) (Fig. 5.4 repeats it with 2.4a)"}
  offline_identification: {value: c, unit: "-", source: "thesis 5.3.2: identification with (2.4c)"}
  indirect_adaptive: {value: c, unit: "-", source: "thesis 4.1 / 5.4.1: (5.28) uses (2.4c)"}
  direct_adaptive: {value: a, unit: "-", source: "thesis 5.5.1: (2.4a), so x_r derivatives stay out of the error dynamics"}
  integral: {value: a, unit: "-", source: "assumed: thesis silent; (5.64) comes from the (2.4a) steady state (5.6)"}
  rate_varying_integral: {value: a, unit: "-", source: "assumed: as integral"}
