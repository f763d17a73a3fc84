"""``hydro run SCENARIO --core|--graph [--json]``: run a scenario file and print its force metrics."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    parser = commands.add_parser("run", help="run a scenario file (scenarios/*.yaml) and print its metrics")
    parser.add_argument("scenario", type=Path, help="scenario YAML file (format: scenarios/README.md)")
    where = parser.add_mutually_exclusive_group(required=True)
    where.add_argument("--core", action="store_true", help="run in process (plant + controllers, no ROS)")
    where.add_argument("--graph", action="store_true", help="run the ROS 2 node graph, one process per node")
    parser.add_argument(
        "--mode", choices=("lockstep", "realtime"), default="lockstep", help="graph clock mode"
    )
    parser.add_argument("--bag", type=Path, default=None, help="graph: record the run to this rosbag2 (MCAP)")
    parser.add_argument(
        "--compose",
        action="store_true",
        help="graph: the controller nodes share one process (faster on 2 cores)",
    )
    parser.add_argument(
        "--realtime-priority",
        type=int,
        default=None,
        help="graph: SCHED_FIFO priority of the driver and controller nodes, 0 = normal scheduling "
        "(default 20; refused without CAP_SYS_NICE: normal scheduling, with a warning)",
    )
    parser.add_argument(
        "--plots", type=Path, default=None, help="write the run's figure (PNG) into this folder"
    )
    parser.add_argument("--json", action="store_true", help="print the metrics and duration_s as JSON")
    parser.add_argument("--out", type=Path, default=None, help="also write the time series (.npz)")
    parser.set_defaults(run=run_command)
    register_studies(commands, groups)


def run_command(args: argparse.Namespace) -> int:
    from hydro.scenario.spec import load_scenario, run_scenario

    scenario = load_scenario(args.scenario)
    extra: dict[str, Any] = {}
    if args.graph:
        from hydro.graph.run import result_from_bag, run_graph

        graph_run = run_graph(  # node logs and parameter files in <bag>.logs, next to the bag
            args.scenario, mode=args.mode, bag=args.bag, compose=args.compose,
            realtime_priority=args.realtime_priority,
        )  # fmt: skip
        result = result_from_bag(graph_run.bag, scenario)
        extra = {
            "bag": str(graph_run.bag),
            "wall_s": round(graph_run.wall_s, 3),
            "mode": args.mode,
            "processes": len(graph_run.exit_codes),
        }
        if graph_run.missing:  # the figures then come from an incomplete record: say so, loudly
            extra["bag_missing_samples"] = {t: len(ks) for t, ks in graph_run.missing.items()}
            print(f"WARNING: the bag lacks samples the graph computed: {extra['bag_missing_samples']}",
                  file=sys.stderr)  # fmt: skip
    else:
        result = run_scenario(scenario)
    metrics: dict[str, Any] = dict(result.metrics())
    if args.out is not None:
        result.save_npz(args.out)
    if args.plots is not None:
        from hydro.scenario.figures import run_figure

        args.plots.mkdir(parents=True, exist_ok=True)
        where = f"graph, {args.mode}" if args.graph else "in process"
        extra["figure"] = str(
            run_figure(result, f"{scenario.name} ({where})", args.plots / f"{scenario.name}.png")
        )
    if args.json:
        print(json.dumps({**metrics, "duration_s": scenario.duration, **extra}, indent=2, sort_keys=True))
        return 0
    print(f"scenario {scenario.name}: {scenario.description}")
    print(f"  simulated {scenario.duration:g} s at T = {scenario.control_period * 1e3:g} ms")
    for key, value in {**metrics, **extra}.items():
        text = value if isinstance(value, str) else ("—" if value is None else f"{value:.6g}")
        print(f"  {key:24s} {text}")
    return 0


def register_studies(commands: Any, groups: dict[str, Any]) -> None:
    for name, helptext in (
        ("impedance", "ch. 4.3: free-space step, 150 N regulation, 0.1 Hz tracking, interrupted circle"),
        ("force", "ch. 5: every modifier x 3 stiffnesses x 3 starts, experiment-like runs, gain sweeps"),
    ):
        study = groups["study"].add_parser(name, help=helptext)
        study.add_argument("--out", type=Path, required=True, help="output directory")
        study.add_argument("--quick", action="store_true", help="reduced set, shortened runs")
        study.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
        study.add_argument("--no-figures", action="store_true", help="skip the PNGs")
        study.set_defaults(run=study_impedance if name == "impedance" else study_force)
    identify = commands.add_parser("identify", help="off-line identification (5.16-5.22) on the benchmark")
    identify.add_argument("--json", action="store_true", help="print the result as JSON")
    identify.add_argument("--scenario", type=Path, default=None, help="plate/plant from this scenario file")
    identify.set_defaults(run=identify_command)
    bench = groups["bench"].add_parser("force", help="real-time factor of plant + NPI + impedance + modifier")
    bench.add_argument("--json", action="store_true", help="print the result as JSON")
    bench.add_argument("--runs", type=int, default=5, help="runs (the median is reported)")
    bench.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    bench.add_argument("--scenario", type=Path, default=None, help="scenario (default: the benchmark)")
    bench.set_defaults(run=bench_force)


def study_impedance(args: argparse.Namespace) -> int:
    from hydro.scenario.impedance_study import run_impedance_study

    metrics = run_impedance_study(args.out, args.quick, args.workers, not args.no_figures)
    failed = [name for name, m in metrics.items() if "error" in m]
    print(
        f"wrote {args.out / 'metrics.json'}, {args.out / 'report.md'}"
        + (f"; failed: {failed}" if failed else "")
    )
    return 0


def study_force(args: argparse.Namespace) -> int:
    from hydro.scenario.force_study import run_force_study

    run_force_study(args.out, args.quick, args.workers, not args.no_figures)
    print(f"wrote {args.out / 'metrics.json'}, {args.out / 'sweeps.json'}, {args.out / 'report.md'}")
    return 0


def _default_scenario() -> Path:
    from hydro.scenario.force_study import SCENARIOS

    return SCENARIOS / "benchmark.yaml"


def identify_command(args: argparse.Namespace) -> int:
    import dataclasses

    from hydro.scenario.core import build
    from hydro.scenario.force_loop import run_force_loop
    from hydro.scenario.spec import ModifierSpec, load_scenario

    base = load_scenario(args.scenario or _default_scenario())
    probe = dataclasses.replace(base, modifier=ModifierSpec("offline_identification", {"probe_depth": 0.02}))
    probe = probe.with_(duration=20.0 + 0.5)  # two 10 s steps (Fig. 5.2), then a little regulation
    plant, controllers, source = build(probe)
    run_force_loop(plant, controllers, source.controller, source.f_r, source.reference, False, [],
                   probe.control_period, True)  # fmt: skip
    modifier: Any = source.controller.modifier
    state = modifier.state
    estimate = modifier.estimate
    result = {
        "f2_n": state["f_2"],
        "f1_plus_f2_n": state["f_total"],
        "xe_hat_m": None if estimate is None else estimate.x_e_hat,
        "ke_hat_n_per_m": None if estimate is None else estimate.k_e_hat,
        "xe_true_m": base.plate.x_e,
        "ke_true_n_per_m": base.plate.k_e,
        "x_ei_m": state["x_ei"],
    }
    if modifier.failure:
        result["failure"] = modifier.failure
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        for key, value in result.items():
            print(f"{key:16s} {value}")
    return 0 if estimate is not None else 1


def machine() -> dict[str, Any]:
    import os
    import platform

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
    import statistics
    import time

    from hydro.scenario.core import build
    from hydro.scenario.force_loop import run_force_loop
    from hydro.scenario.spec import load_scenario

    if args.runs < 1 or args.duration <= 0:
        raise ValueError("--runs must be >= 1 and --duration > 0")
    scenario = load_scenario(args.scenario or _default_scenario())
    warm = scenario.with_(duration=0.1)
    plant, controllers, source = build(warm)  # compile / load the numba caches outside the timing
    run_force_loop(plant, controllers, source.controller, source.f_r, source.reference, source.moving, [],
                   warm.control_period, source.has_estimates)  # fmt: skip
    scenario = scenario.with_(
        duration=round(args.duration / scenario.control_period) * scenario.control_period
    )
    loop_s, cpu_s, build_s = [], [], []
    for _ in range(args.runs):
        start = time.perf_counter()
        plant, controllers, source = build(scenario)
        built, cpu = time.perf_counter(), time.process_time()
        run_force_loop(plant, controllers, source.controller, source.f_r, source.reference, source.moving,
                       [], scenario.control_period, source.has_estimates)  # fmt: skip
        loop_s.append(time.perf_counter() - built)
        cpu_s.append(time.process_time() - cpu)
        build_s.append(built - start)
    median = statistics.median(loop_s)
    result = {
        "scenario": scenario.name,
        "modifier": scenario.modifier.name,
        "simulated_s": scenario.duration,
        "runs": args.runs,
        "loop_wall_s_median": median,
        "real_time_factor": scenario.duration / median,
        "real_time_factor_min": scenario.duration / max(loop_s),
        "real_time_factor_max": scenario.duration / min(loop_s),
        "us_per_period": 1e6 * median / scenario.n_steps,
        "cpu_time_factor": scenario.duration / statistics.median(cpu_s),
        "setup_wall_s_median": statistics.median(build_s),
        "machine": machine(),
    }
    if args.json:
        print(json.dumps(result, indent=2))
    else:
        print(f"{scenario.name} ({scenario.modifier.name}): {result['real_time_factor']:.1f}x real time "
              f"(median of {args.runs}, {result['us_per_period']:.1f} us per period; "
              f"{result['cpu_time_factor']:.1f}x on CPU time; setup "
              f"{result['setup_wall_s_median']:.2f} s) on {result['machine']['cpu']}")  # fmt: skip
    return 0
