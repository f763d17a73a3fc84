# Benchmark set-points of thesis ch. 4.2 for joint 2 (Figs 4.5-4.48). The thesis's figures are not in the
# transcription; the text gives: step + ramp and a 1 Hz sine of diminishing amplitude, each "large" and
# "small" (tenfold smaller), and that the large step at t = 8 s saturates the valve with the error crossing
# zero at t = 8.6 s. Everything else below is assumed and says why.
step_ramp:
  rest: {value: 1.0, unit: s, source: "assumed: settle the initial state before anything moves"}
  ramp_duration: {value: 5.0, unit: s, source: "assumed: ramp from t = 1 s to t = 6 s"}
  ramp_amplitude_large: {value: 10.0, unit: deg, source: "assumed: 2 deg/s ramp, well below the ~14 deg/s saturated speed"}
  hold: {value: 2.0, unit: s, source: "assumed: hold to t = 8 s, where the thesis's large step happens"}
  step_large: {value: -10.0, unit: deg, source: "assumed: back to the start; at ~14 deg/s the error crosses zero ~0.7 s later (thesis: 0.6 s)"}
  settle: {value: 6.0, unit: s, source: "assumed: time to settle (hunting shows) after the step"}
sine:
  rest: {value: 1.0, unit: s, source: "assumed"}
  frequency: {value: 1.0, unit: Hz, source: "thesis 4.2 (1 Hz sine of diminishing amplitude)"}
  amplitude_large: {value: 1.5, unit: deg, source: "assumed: peak set-point speed 2*pi*1.5 = 9.4 deg/s, inside the saturated speed (plant: 10.1 deg/s down, 11.8 up; thesis tuning speed 14)"}
  cycles: {value: 10.0, unit: "1", source: "assumed: amplitude falls linearly to 0 over 10 cycles"}
  settle: {value: 2.0, unit: s, source: "assumed: rest after the sine"}
small_scale: {value: 0.1, unit: "1", source: "thesis 4.2: the small tests are tenfold smaller"}
tracking_allowance: {value: 0.25, unit: s, source: "assumed: a quarter period (breakaway from rest) excluded from tracking windows"}
peak_to_peak_min: {value: 0.2, unit: deg, source: "thesis 4.2.8: tracking is judged down to 0.2 deg peak-to-peak"}
