"""``hydro bench impedance``: the outer loop's time per tick, each modifier, on a perfect joint positioner.

The outer loop is the force-reference modifier + impedance filter + joint set-points.
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from hydro.base import checks
from hydro.base.clock import CONTROL_PERIOD
from hydro.impedance import regulation_form, study_target
from hydro.loops.ideal import spring_force
from hydro.loops.outer import ImpedanceController
from hydro.modifiers import MODIFIERS, make_modifier
from hydro.plant.kinematics import forward_kinematics, inverse_kinematics
from hydro.plant.params import load_params
from hydro.scenario.spec import samples_in


def bench_impedance(args: argparse.Namespace) -> int:
    """Time the outer loop per tick for each modifier and print µs per tick and real-time factor; return 0."""
    period = CONTROL_PERIOD
    checks.runs("--repeat", args.repeat)
    steps = samples_in("--seconds", args.seconds, period)
    params = load_params(None)  # the packaged arm on its benchmark plate
    a2, x_e, k_e = params.a2, params.x_e, params.k_e
    q_start, _ = inverse_kinematics(np.array([1.25, 0.0, -x_e]), a2, 0.0)
    print(
        f"{'modifier':24s} {'us/tick':>9s} {'x real time':>12s}   (perfect joint positioner, {steps} ticks)"
    )
    for name in MODIFIERS:
        target = study_target("force_regulation", regulation_form(name))
        times = []
        for _ in range(args.repeat):
            controller = ImpedanceController(target, make_modifier(name, period=period), a2, period)
            q, qd = q_start.copy(), np.zeros(3)
            controller.reset(q, qd, 0.0, 1000.0)
            start = time.perf_counter()
            for _ in range(steps):
                f = spring_force(-forward_kinematics(q, a2)[2], x_e, k_e)
                setpoint = controller.step(q, qd, f, 1000.0)
                q, qd = setpoint.theta, setpoint.theta_dot
            times.append((time.perf_counter() - start) / steps)
        per_tick = statistics.median(times)
        print(f"{name:24s} {per_tick * 1e6:9.1f} {period / per_tick:12.0f}")
    return 0
