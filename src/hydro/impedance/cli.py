"""``hydro bench impedance``: cost per control tick of the PBIC outer loop (modifier + filter + IK)."""

from __future__ import annotations

import argparse
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    parser = groups["bench"].add_parser(
        "impedance",
        help="outer loop (force-reference modifier + impedance filter + joint set-points) per tick",
    )
    parser.add_argument("--seconds", type=float, default=20.0, help="simulated seconds per run (default 20)")
    parser.add_argument("--repeat", type=int, default=3, help="runs per modifier; the median is reported")
    parser.set_defaults(run=run_bench)


def run_bench(args: argparse.Namespace) -> int:
    import statistics
    import time

    import numpy as np

    from hydro.impedance import regulation_form, study_target
    from hydro.impedance.ideal_loop import spring_force
    from hydro.impedance.pbic import ImpedanceController
    from hydro.modifiers import MODIFIERS, make_modifier
    from hydro.plant.kinematics import forward_kinematics, inverse_kinematics

    if args.seconds <= 0 or args.repeat < 1:
        raise ValueError("--seconds must be > 0 and --repeat >= 1")
    period, a2, x_e, k_e = 0.002, 0.15, 0.13, 70_000.0
    steps = round(args.seconds / period)
    q_start, _ = inverse_kinematics(np.array([1.25, 0.0, -x_e]), a2, 0.0)
    print(
        f"{'modifier':24s} {'us/tick':>9s} {'x real time':>12s}   (perfect joint positioner, {steps} ticks)"
    )
    for name in MODIFIERS:
        target = study_target("force_regulation", regulation_form(name))
        times = []
        for _ in range(args.repeat):
            controller = ImpedanceController(target, make_modifier(name), a2, period)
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
