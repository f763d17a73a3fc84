"""``hydro bench …``: every benchmark's sub-command, each run by its own module of :mod:`hydro.bench`.

``plant`` (:mod:`hydro.bench.plant`), ``closed-loop``, ``impedance``, ``force`` (the in-process loops),
``faults`` (fault injection into a running graph), ``graph`` (the node graph's speed and punctuality),
``wire`` (one chain message's codec), ``bag-write`` and ``recorder-kill`` (recording).

The benchmarks are imported when a command runs, not when it is registered (a measured start-up cost:
``hydro --help`` imports every command module; importing the plant's modules takes 0.6 s, the graph bench
with rosbags and the graph runner 1.0 s, ``hydro.bag`` ~0.9 s, the loops with numba and the figures 1.3 s,
median of 5 on the 2-core VM at load average 15, CPU time).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from hydro.base.paths import SCENARIOS


def register(commands: Any, groups: dict[str, Any]) -> None:
    """Add the ``hydro bench`` benchmarks to the command line's ``bench`` group."""
    bench = groups["bench"].add_parser("plant", help="plant real-time factor and step accuracy")
    bench.add_argument("--json", action="store_true", help="print JSON (the only format)")
    bench.add_argument("--params", default=None, help="plant parameter file (default: unimate.yaml)")
    bench.add_argument("--repeats", type=int, default=5, help="timed runs (median reported)")
    bench.set_defaults(run=_plant)
    bench = groups["bench"].add_parser("closed-loop", help="real-time factor of plant + NPI on three joints")
    bench.add_argument("--json", action="store_true", help="print the result as JSON")
    bench.add_argument(
        "--params", type=Path, default=None, help="plant parameter file (default: unimate.yaml)"
    )
    bench.add_argument("--runs", type=int, default=5, help="runs (the median is reported)")
    bench.add_argument("--duration", type=float, default=10.0, help="simulated seconds per run")
    bench.set_defaults(run=_closed_loop)
    impedance = groups["bench"].add_parser(
        "impedance",
        help="outer loop (force-reference modifier + impedance filter + joint set-points) per tick",
    )
    impedance.add_argument(
        "--seconds", type=float, default=20.0, help="simulated seconds per run (default 20)"
    )
    impedance.add_argument("--repeat", type=int, default=3, help="runs per modifier; the median is reported")
    impedance.set_defaults(run=_impedance)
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
    force.set_defaults(run=_force)
    faults = groups["bench"].add_parser("faults", help="fault injection into a running graph, with figures")
    faults_arguments(faults)
    faults.set_defaults(run=_faults)
    parser = groups["bench"].add_parser("graph", help="node graph: lockstep speed, realtime rate and latency")
    parser.add_argument("--scenario", type=Path, default=SCENARIOS / "benchmark.yaml")
    parser.add_argument("--realtime-seconds", type=float, default=60.0, help="length of the realtime run [s]")
    parser.add_argument("--lockstep-seconds", type=float, default=10.0, help="simulated length, lockstep [s]")
    parser.add_argument(
        "--realtime-period", type=float, default=None, help="control period of the realtime run [s] (5 ms)"
    )
    parser.add_argument("--runs", type=int, default=3, help="lockstep runs per layout (median reported)")
    parser.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    parser.set_defaults(run=_graph)
    wire = groups["bench"].add_parser("wire", help="CDR codec of the nodes vs rosbags and rclpy, per message")
    wire.add_argument("--runs", type=int, default=7, help="runs, interleaved (median reported)")
    wire.add_argument("--calls", type=int, default=5_000, help="calls per operation and run")
    wire.set_defaults(run=_wire)
    write = groups["bench"].add_parser(
        "bag-write", help="bag writer: messages/s before/after, flush and fsync cost"
    )
    write.add_argument("--messages", type=int, default=50_000, help="messages per flat-out run")
    write.add_argument("--runs", type=int, default=5, help="flat-out runs per writer (median reported)")
    write.add_argument("--pace-hz", type=float, default=5_000.0, help="messages/s of the paced run")
    write.add_argument("--pace-seconds", type=float, default=6.0, help="length of the paced run [s]")
    write.add_argument("--dir", type=Path, default=None, help="folder for the bags (default: system temp)")
    write.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    write.set_defaults(run=_bag_write)

    live = groups["bench"].add_parser(
        "live", help="a realtime graph with its live view and two Foxglove clients vs without: missed periods"
    )
    live.add_argument("--scenario", type=Path, default=SCENARIOS / "benchmark.yaml")
    live.add_argument("--seconds", type=float, default=30.0, help="simulated seconds per run")
    live.add_argument("--period", type=float, default=None, help="control period [s] (default 5 ms)")
    live.add_argument("--runs", type=int, default=3, help="runs per setting, interleaved (medians)")
    live.set_defaults(run=_live)
    kill = groups["bench"].add_parser("recorder-kill", help="bag seconds lost when the recorder is SIGKILLed")
    kill.add_argument("--scenario", type=Path, default=SCENARIOS / "benchmark.yaml")
    kill.add_argument("--kills", type=int, default=5, help="graphs started, one kill each (median reported)")
    kill.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime")
    kill.add_argument("--seed", type=int, default=None, help="seed of the kill moments")
    kill.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    kill.set_defaults(run=_recorder_kill)


def faults_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the options of ``hydro bench faults`` to ``parser``.

    The same options serve here and in the executable that runs its cases (:mod:`hydro_bringup.fault_bench`).
    """
    parser.add_argument("--scenario", type=Path, default=SCENARIOS / "benchmark.yaml")
    parser.add_argument(
        "--period",
        type=float,
        default=None,
        help="control period [s] (default: hydro.bench.graph.REALTIME_PERIOD_S, 5 ms)",
    )
    parser.add_argument("--hold-seconds", type=float, default=10.0, help="e-stop hold before the reset [s]")
    parser.add_argument(
        "--spurious-seconds", type=float, default=600.0, help="healthy realtime run for spurious trips [s]"
    )
    parser.add_argument("--recorder-kills", type=int, default=3, help="recorder SIGKILLs (bag seconds lost)")
    parser.add_argument("--only", nargs="*", default=[], help="cases whose name starts with these")
    parser.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")


def _plant(args: argparse.Namespace) -> int:
    from hydro.bench.plant import bench
    from hydro.plant.params import load_params

    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    print(json.dumps(bench(load_params(args.params), repeats=args.repeats), indent=2))
    return 0


def _closed_loop(args: argparse.Namespace) -> int:
    from hydro.bench.closed_loop import bench_closed_loop

    return bench_closed_loop(args)


def _impedance(args: argparse.Namespace) -> int:
    from hydro.bench.impedance import bench_impedance

    return bench_impedance(args)


def _force(args: argparse.Namespace) -> int:
    from hydro.bench.force import bench_force

    return bench_force(args)


def _faults(args: argparse.Namespace) -> int:
    from hydro.bench.faults import run_bench

    return run_bench(args)


def _live(args: argparse.Namespace) -> int:
    import json

    from hydro.base import checks
    from hydro.bench.graph import REALTIME_PERIOD_S
    from hydro.bench.live import bench_live

    checks.runs("--runs", args.runs)
    period = REALTIME_PERIOD_S if args.period is None else args.period
    print(json.dumps(bench_live(args.scenario, args.seconds, period, args.runs), indent=2))
    return 0


def _graph(args: argparse.Namespace) -> int:
    from hydro.base import checks
    from hydro.bench.graph import REALTIME_PERIOD_S, main_json
    from hydro.scenario.spec import load_scenario, samples_in

    period = REALTIME_PERIOD_S if args.realtime_period is None else args.realtime_period
    if not 0.0 < period <= 0.1:
        raise ValueError(f"--realtime-period must be in (0, 0.1] s, got {period:g}")
    checks.runs("--runs", args.runs)
    scenario = load_scenario(args.scenario)
    samples_in("--lockstep-seconds", args.lockstep_seconds, scenario.control_period)
    samples_in("--realtime-seconds", args.realtime_seconds, period)
    print(main_json(args.scenario, args.realtime_seconds, args.lockstep_seconds, period, args.runs))
    return 0


def _wire(args: argparse.Namespace) -> int:

    from hydro.base import checks
    from hydro.bench.wire import run_bench

    checks.runs("--runs", args.runs)
    if checks.count("--calls", args.calls) < 1:
        raise ValueError(f"--calls must be at least 1, got {args.calls}")
    return run_bench(args.runs, args.calls)


def _bag_write(args: argparse.Namespace) -> int:
    from hydro.bench.bag_write import bench_bag_write

    if args.messages < 1 or args.runs < 1 or args.pace_hz <= 0 or args.pace_seconds <= 0:
        raise ValueError("--messages, --runs, --pace-hz and --pace-seconds must be positive")
    result = bench_bag_write(args.messages, args.runs, args.pace_hz, args.pace_seconds, args.dir)
    print(json.dumps(result, indent=None if args.json else 2))
    return 0


def _recorder_kill(args: argparse.Namespace) -> int:
    import sys

    from hydro.bench.recorder_kill import recorder_kill_loss

    result = recorder_kill_loss(
        args.scenario, args.kills, args.mode, seed=args.seed, progress=lambda s: print(s, file=sys.stderr)
    )
    print(json.dumps(result, indent=None if args.json else 2))
    return 0
