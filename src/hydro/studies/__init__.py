"""The thesis's studies on the closed loops (ch. 4.2 position control, ch. 4.3 impedance control, ch. 5
force regulation) with their metrics, reports and figures, the benchmarks, and the ``hydro`` commands that
run them."""
