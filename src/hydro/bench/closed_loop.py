"""``hydro bench closed-loop``: the real-time factor of plant + NPI on three joints, in process.

Both the fused position loop and the runner are timed.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time

import numpy as np

from hydro.base import checks
from hydro.base.clock import CONTROL_PERIOD
from hydro.control.controller import JointControllers
from hydro.control.setpoints import benchmark, shortened
from hydro.loops.position import run_position_loop
from hydro.loops.runner import Trajectory, run
from hydro.scenario.spec import samples_in
from hydro.studies.position import JOINT, default_plant_setup


def bench_closed_loop(args: argparse.Namespace) -> int:
    """Time plant + NPI on three joints (fused loop and runner) and print the real-time factors; return 0."""
    dt = CONTROL_PERIOD
    checks.runs("--runs", args.runs)
    samples_in("--duration", args.duration, dt)
    setup = default_plant_setup(params_path=args.params)
    bench = shortened(benchmark("large_sine", dt), args.duration)
    source = Trajectory.hold_except(setup.q0, JOINT, bench.q_d, bench.qd_d, bench.qdd_d)
    # joints 1 and 3 move too (smaller sines), so all three NPI controllers and actuators work
    source.q_d[:, 0] += 0.5 * bench.q_d
    source.qd_d[:, 0] += 0.5 * bench.qd_d
    source.qdd_d[:, 0] += 0.5 * bench.qdd_d
    scale = 0.005 / np.radians(1.5)  # 1.5° ↔ 5 mm of extension (peak 3 cm/s, inside its 7 cm/s)
    source.q_d[:, 2] += scale * bench.q_d
    source.qd_d[:, 2] += scale * bench.qd_d
    source.qdd_d[:, 2] += scale * bench.qdd_d

    def once(n: int, fused: bool = True) -> tuple[float, float]:
        plant = setup.make()
        controllers = JointControllers("npi", dt, setup.joint_gains, resolution=setup.resolution)
        part = Trajectory(source.q_d[:n], source.qd_d[:n], source.qdd_d[:n])
        wall, cpu = time.perf_counter(), time.process_time()
        if fused:
            run_position_loop(plant, controllers, part, dt)
        else:
            run(plant, controllers, part, n, dt)
        return time.perf_counter() - wall, time.process_time() - cpu

    once(50)  # compile / warm caches
    once(50, fused=False)
    n = len(source)
    times = [once(n) for _ in range(args.runs)]
    runner_times = [once(n, fused=False) for _ in range(args.runs)]
    simulated = n * dt
    factors = [simulated / wall for wall, _ in times]
    result = {
        "real_time_factor": statistics.median(factors),
        "cpu_time_factor": statistics.median(simulated / max(cpu, 1e-9) for _, cpu in times),
        "runner_real_time_factor": statistics.median(simulated / wall for wall, _ in runner_times),
        "runner_cpu_time_factor": statistics.median(simulated / max(cpu, 1e-9) for _, cpu in runner_times),
        "runs": args.runs,
        "simulated_s_per_run": simulated,
        "wall_s_median": statistics.median(wall for wall, _ in times),
        "factors": factors,
        "control_period_s": dt,
        "joints": 3,
        "law": "npi",
        "engine": "hydro.loops.position.run_position_loop (fused); runner_*: hydro.loops.runner.run",
        "load_average_1min": os.getloadavg()[0],
        "cpus": os.cpu_count(),
        "target": 50.0,
        "note": "wall-clock factor; cpu_time_factor excludes time the process waited for a core",
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(
            f"closed loop (plant + NPI, 3 joints, T = {dt * 1e3:.0f} ms): "
            f"{result['real_time_factor']:.0f}× real time (median of {args.runs})"
        )
    return 0
