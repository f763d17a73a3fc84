"""The thesis's studies on the closed loops, with their metrics, reports and figures.

The studies: ch. 4.2 position control, ch. 4.3 impedance control, ch. 5 force regulation; with them the
benchmarks, and the ``hydro`` commands that run them.
"""
