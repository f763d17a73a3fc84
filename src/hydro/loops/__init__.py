"""The blocks of Fig. 4.1 closed into loops in process.

The runner, the fused position and force loops, the outer loop of PBIC and what it records, the
perfect-positioner loop, and a scenario built and run from its wiring (``hydro.loops.build``).
"""
