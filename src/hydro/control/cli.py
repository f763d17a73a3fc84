"""``hydro study position`` and ``hydro bench closed-loop``."""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    study = groups["study"].add_parser("position", help="ch. 4: every position-control law on every input")
    study.add_argument("--out", type=Path, required=True, help="output directory")
    study.add_argument("--laws", nargs="+", default=None, help="subset of laws (default: all)")
    study.add_argument("--inputs", nargs="+", default=None, help="subset of inputs (default: all four)")
    study.add_argument("--until", type=float, default=None, help="cut every input at this time (s)")
    study.add_argument("--no-figures", action="store_true", help="skip the PNGs")
    study.add_argument(
        "--gain-set", default="simulation", help="gain set of gains.yaml for joint 2 (simulation, experiment)"
    )
    study.add_argument(
        "--params", type=Path, default=None, help="plant parameter file (default: unimate.yaml)"
    )
    study.add_argument(
        "--set", action="append", default=[], metavar="GAIN=VALUE",
        help="override a joint-2 gain of the simulation set, in SI (e.g. k_p=500); repeatable",
    )  # fmt: skip
    study.set_defaults(run=study_position)
    bench = groups["bench"].add_parser("closed-loop", help="real-time factor of plant + NPI on three joints")
    bench.add_argument("--json", action="store_true", help="print the result as JSON")
    bench.add_argument(
        "--params", type=Path, default=None, help="plant parameter file (default: unimate.yaml)"
    )
    bench.add_argument("--runs", type=int, default=5, help="runs (the median is reported)")
    bench.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    bench.set_defaults(run=bench_closed_loop)


def _progress(done: int, total: int, law: str, name: str, seconds: float) -> None:
    bar = "#" * (20 * done // total)
    sys.stderr.write(f"\r[{bar:<20}] {done:2d}/{total} {law} × {name} ({seconds:.1f} s)".ljust(78))
    if done == total:
        sys.stderr.write("\n")
    sys.stderr.flush()


def study_position(args: argparse.Namespace) -> int:
    from hydro.control.gains import GAIN_NAMES, LAWS, law_id, load_gains
    from hydro.control.setpoints import INPUTS
    from hydro.control.study import default_plant_setup, write_study

    laws = args.laws or list(LAWS)
    for law in laws:
        law_id(law)  # refuse unknown names before running anything
    inputs = args.inputs or list(INPUTS)
    for name in inputs:
        if name not in INPUTS:
            raise ValueError(f"input must be one of {', '.join(INPUTS)}, got {name!r}")
    changes = {}
    for item in args.set:
        name, _, value = item.partition("=")
        if name not in GAIN_NAMES or not value:
            raise ValueError(f"--set must be GAIN=VALUE, GAIN one of {', '.join(GAIN_NAMES)}; got {item!r}")
        changes[name] = float(value)
    gains = load_gains(args.gain_set).with_(**changes)
    note = f"Gains changed from the thesis's set for this run (SI): {changes}." if changes else ""
    if args.gain_set != "simulation":
        note += f"\n\nJoint-2 gains: the `{args.gain_set}` set of gains.yaml."
    if args.params is not None:
        note += f"\n\nPlant parameters from `{args.params}` (not the packaged unimate.yaml)."
    sys.stderr.write(f"hydro study position: {len(laws)} laws × {len(inputs)} inputs → {args.out}\n")
    summary = write_study(
        args.out, laws=laws, inputs=inputs, until=args.until, figures=not args.no_figures,
        progress=_progress, gains=gains, extra_report=note,
        setup=default_plant_setup(params_path=args.params),
    )  # fmt: skip
    held = sum(c.holds for c in summary["claims"])
    print(
        f"wrote {args.out / 'metrics.json'} and {args.out / 'report.md'}; "
        f"ranking claims holding: {held}/{len(summary['claims'])}"
    )
    return 0


def bench_closed_loop(args: argparse.Namespace) -> int:
    import numpy as np

    from hydro.control.controller import JointControllers
    from hydro.control.loop import run_position_loop
    from hydro.control.setpoints import benchmark, shortened
    from hydro.control.study import JOINT, default_plant_setup
    from hydro.scenario.runner import DEFAULT_DT, Trajectory, run

    if args.runs < 1 or not args.duration > 0:
        raise ValueError(f"runs must be >= 1 and duration > 0, got {args.runs}, {args.duration}")
    dt = DEFAULT_DT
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
        "engine": "hydro.control.loop.run_position_loop (fused); runner_*: hydro.scenario.runner.run",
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
