"""``hydro bench closed-loop``, ``hydro bench impedance``, ``hydro bench force``: the in-process loops' speed;
``hydro bench faults``: fault injection into a running graph (:mod:`hydro.studies.faults`).

The loops and blocks are imported when a command runs, not when it is registered (a measured start-up
cost: ``hydro --help`` imports every command module; the figures are in ``hydro.studies.cli``).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import time
from pathlib import Path
from typing import Any

from hydro.base import checks


def register(commands: Any, groups: dict[str, Any]) -> None:
    bench = groups["bench"].add_parser("closed-loop", help="real-time factor of plant + NPI on three joints")
    bench.add_argument("--json", action="store_true", help="print the result as JSON")
    bench.add_argument(
        "--params", type=Path, default=None, help="plant parameter file (default: unimate.yaml)"
    )
    bench.add_argument("--runs", type=int, default=5, help="runs (the median is reported)")
    bench.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    bench.set_defaults(run=bench_closed_loop)
    impedance = groups["bench"].add_parser(
        "impedance",
        help="outer loop (force-reference modifier + impedance filter + joint set-points) per tick",
    )
    impedance.add_argument(
        "--seconds", type=float, default=20.0, help="simulated seconds per run (default 20)"
    )
    impedance.add_argument("--repeat", type=int, default=3, help="runs per modifier; the median is reported")
    impedance.set_defaults(run=bench_impedance)
    force = groups["bench"].add_parser("force", help="real-time factor of plant + NPI + impedance + modifier")
    force.add_argument("--json", action="store_true", help="print the result as JSON")
    force.add_argument("--runs", type=int, default=5, help="runs (the median is reported)")
    force.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    force.add_argument(
        "--scenario", type=Path, default=None, help="one scenario as is (default: benchmark per modifier)"
    )
    force.add_argument(
        "--modifier", action="append", default=None, help="only this modifier (repeat; default: every one)"
    )
    force.set_defaults(run=bench_force)
    faults = groups["bench"].add_parser("faults", help="fault injection into a running graph, with figures")
    faults.add_argument("--scenario", type=Path, default=Path("scenarios/benchmark.yaml"))
    faults.add_argument(
        "--period",
        type=float,
        default=None,
        help="control period [s] (default: hydro.graph.bench.REALTIME_PERIOD_S, 5 ms)",
    )
    faults.add_argument("--hold-seconds", type=float, default=10.0, help="e-stop hold before the reset [s]")
    faults.add_argument(
        "--spurious-seconds", type=float, default=600.0, help="healthy realtime run for spurious trips [s]"
    )
    faults.add_argument("--recorder-kills", type=int, default=3, help="recorder SIGKILLs (bag seconds lost)")
    faults.add_argument("--only", nargs="*", default=[], help="cases whose name starts with these")
    faults.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    faults.set_defaults(run=_bench_faults)


def machine() -> dict[str, Any]:
    """The machine a figure was measured on: CPU model, cores, Python, load."""
    model = platform.processor() or ""
    try:
        with open("/proc/cpuinfo", encoding="utf-8") as stream:
            for line in stream:
                if line.startswith("model name"):
                    model = line.split(":", 1)[1].strip()
                    break
    except OSError:
        pass
    load = os.getloadavg() if hasattr(os, "getloadavg") else (float("nan"),) * 3
    return {"cpu": model, "cores": os.cpu_count(), "python": platform.python_version(),
            "load_average_1min": load[0]}  # fmt: skip


def bench_closed_loop(args: argparse.Namespace) -> int:
    import numpy as np

    from hydro.base.clock import CONTROL_PERIOD
    from hydro.control.controller import JointControllers
    from hydro.control.setpoints import benchmark, shortened
    from hydro.loops.position import run_position_loop
    from hydro.loops.runner import Trajectory, run
    from hydro.scenario.spec import samples_in
    from hydro.studies.position import JOINT, default_plant_setup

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


def bench_impedance(args: argparse.Namespace) -> int:
    import numpy as np

    from hydro.base.clock import CONTROL_PERIOD
    from hydro.impedance import regulation_form, study_target
    from hydro.loops.ideal import spring_force
    from hydro.loops.outer import ImpedanceController
    from hydro.modifiers import MODIFIERS, make_modifier
    from hydro.plant.kinematics import forward_kinematics, inverse_kinematics
    from hydro.plant.params import load_params
    from hydro.scenario.spec import samples_in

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


def bench_force(args: argparse.Namespace) -> int:
    """Plant + NPI + impedance filter + each modifier, in process (the compiled loop), per modifier: the
    thesis benchmark cell (``scenarios/benchmark.yaml``, 1000 N on 70 000 N/m, touching) with the
    modifier replaced (its defaults; ``known_environment`` given the true plate), or ``--scenario`` as it
    is. Real-time factors in CPU time (the process's own: what a core gives it) and wall time, the median
    of ``--runs`` runs, with the load average before and after and the CPU steal over the runs."""
    import subprocess

    from hydro.base.timing import cpu_times, steal_percent
    from hydro.loops.core import build
    from hydro.loops.force import run_force_loop
    from hydro.modifiers import MODIFIERS
    from hydro.scenario.spec import ModifierSpec, Scenario, load_scenario, samples_in
    from hydro.studies.cases import SCENARIOS

    checks.runs("--runs", args.runs)
    base = load_scenario(args.scenario or SCENARIOS / "benchmark.yaml")
    n = samples_in("--duration", args.duration, base.control_period)
    base = base.with_(duration=n * base.control_period)
    if args.scenario is not None:
        cases = {base.modifier.name: base}
    else:
        cases = {}
        for name in args.modifier or list(MODIFIERS):
            if name not in MODIFIERS:
                raise ValueError(f"--modifier must be one of {', '.join(MODIFIERS)}, got {name!r}")
            parameters = {"x_e": base.plate.x_e, "k_e": base.plate.k_e} if name == "known_environment" else {}
            cases[name] = base.with_(modifier=ModifierSpec(name, parameters))

    def once(scenario: Scenario) -> tuple[float, float]:
        plant, controllers, source = build(scenario)
        wall, cpu = time.perf_counter(), time.process_time()
        run_force_loop(plant, controllers, source, scenario.control_period)
        return time.perf_counter() - wall, time.process_time() - cpu

    def uptime() -> str:
        return subprocess.run(["uptime"], capture_output=True, text=True, check=False).stdout.strip()

    uptime_before = uptime()
    load_before = os.getloadavg()[0]
    steal_before = cpu_times()
    results: dict[str, dict[str, Any]] = {}
    for name, scenario in cases.items():
        once(scenario.with_(duration=0.1))  # compile / load the numba caches outside the timing
        times = [once(scenario) for _ in range(args.runs)]
        walls, cpus = [w for w, _ in times], [c for _, c in times]
        results[name] = {
            "cpu_time_factor": scenario.duration / statistics.median(cpus),
            "real_time_factor": scenario.duration / statistics.median(walls),
            "cpu_us_per_period": 1e6 * statistics.median(cpus) / scenario.n_steps,
            "wall_us_per_period": 1e6 * statistics.median(walls) / scenario.n_steps,
            "cpu_time_factors": [round(scenario.duration / c, 1) for c in cpus],
            "real_time_factors": [round(scenario.duration / w, 1) for w in walls],
        }
    steal = steal_percent(steal_before, cpu_times())
    result = {
        "scenario": base.name if args.scenario is not None else f"{base.name}, modifier replaced",
        "simulated_s_per_run": base.duration,
        "runs": args.runs,
        "control_period_s": base.control_period,
        "modifiers": results,
        "slowest_cpu_time_factor": min(float(r["cpu_time_factor"]) for r in results.values()),
        "machine": machine(),
        "uptime_before": uptime_before,
        "uptime_after": uptime(),
        "load_average_1min_before_after": [load_before, os.getloadavg()[0]],
        "cpu_steal_percent": steal,
        "engine": "hydro.loops.force.run_force_loop (one compiled call per run)",
        "note": "median of the runs; CPU time is the process's own (excludes waiting for a core and steal)",
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        header = ("modifier", "x real time (CPU)", "x real time (wall)", "us/period (CPU)")
        print(f"{header[0]:24s} {header[1]:>18s} {header[2]:>19s} {header[3]:>16s}")
        for name, r in results.items():
            print(f"{name:24s} {r['cpu_time_factor']:18.0f} {r['real_time_factor']:19.0f} "
                  f"{r['cpu_us_per_period']:16.2f}")  # fmt: skip
        print(f"median of {args.runs} runs of {base.duration:g} s; load {load_before:.1f} -> "
              f"{os.getloadavg()[0]:.1f}, CPU steal {steal:.1f} %; {result['machine']['cpu']}")  # fmt: skip
    return 0


def _bench_faults(args: argparse.Namespace) -> int:
    from hydro.studies.faults import run_bench

    return run_bench(args)
