"""``hydro bench force``: the real-time factor of plant + NPI + impedance filter + modifier, per modifier.

Timed in process (the compiled force loop).
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import subprocess
import time
from typing import Any

from hydro.base import checks
from hydro.base.paths import SCENARIOS
from hydro.base.timing import cpu_times, steal_percent
from hydro.loops.build import build
from hydro.loops.force import run_force_loop
from hydro.modifiers import MODIFIERS
from hydro.scenario.spec import ModifierSpec, Scenario, load_scenario, samples_in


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


def bench_force(args: argparse.Namespace) -> int:
    """Time plant + NPI + impedance filter + each modifier, in process (the compiled loop), per modifier.

    The case is the thesis benchmark cell (``scenarios/benchmark.yaml``, 1000 N on 70 000 N/m, touching)
    with the modifier replaced (its defaults; ``known_environment`` given the true plate), or
    ``--scenario`` as it is. Real-time factors in CPU time (the process's own: what a core gives it) and
    wall time, the median of ``--runs`` runs, with the load average before and after and the CPU steal
    over the runs.
    """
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
