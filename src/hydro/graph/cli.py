"""``hydro bench graph``: the node graph's speed (lockstep) and punctuality (realtime); ``hydro bench wire``:
one chain message's encoding and decoding, the nodes' codec beside rosbags' and rclpy's.

The benchmark is imported when the command runs (``hydro --help`` imports every command module; a measured
start-up cost of 1.0 s for ``hydro.graph.bench`` with rosbags and the graph runner, median of 5 on the
2-core VM at load average 15, CPU time).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    parser = groups["bench"].add_parser("graph", help="node graph: lockstep speed, realtime rate and latency")
    parser.add_argument("--scenario", type=Path, default=Path("scenarios/benchmark.yaml"))
    parser.add_argument("--realtime-seconds", type=float, default=60.0, help="length of the realtime run [s]")
    parser.add_argument("--lockstep-seconds", type=float, default=10.0, help="simulated length, lockstep [s]")
    parser.add_argument(
        "--realtime-period", type=float, default=None, help="control period of the realtime run [s] (5 ms)"
    )
    parser.add_argument("--runs", type=int, default=3, help="lockstep runs per layout (median reported)")
    parser.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    parser.set_defaults(run=run_bench)
    wire = groups["bench"].add_parser("wire", help="CDR codec of the nodes vs rosbags and rclpy, per message")
    wire.add_argument("--runs", type=int, default=7, help="runs, interleaved (median reported)")
    wire.add_argument("--calls", type=int, default=5_000, help="calls per operation and run")
    wire.set_defaults(run=run_wire_bench)


def run_bench(args: argparse.Namespace) -> int:
    from hydro.base import checks
    from hydro.graph.bench import REALTIME_PERIOD_S, main_json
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


def run_wire_bench(args: argparse.Namespace) -> int:
    import json

    from hydro.base import checks
    from hydro.graph.wire_bench import bench_wire

    checks.runs("--runs", args.runs)
    if checks.count("--calls", args.calls) < 1:
        raise ValueError(f"--calls must be at least 1, got {args.calls}")
    print(json.dumps(bench_wire(args.runs, args.calls), indent=2))
    return 0
