"""``hydro bench graph``: the node graph's speed (lockstep) and punctuality (realtime)."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    parser = groups["bench"].add_parser("graph", help="node graph: lockstep speed, realtime rate and latency")
    parser.add_argument("--scenario", type=Path, default=Path("scenarios/benchmark.yaml"))
    parser.add_argument("--realtime-seconds", type=float, default=60.0, help="length of the realtime run [s]")
    parser.add_argument("--lockstep-seconds", type=float, default=10.0, help="simulated length, lockstep [s]")
    parser.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    parser.set_defaults(run=run_bench)


def run_bench(args: argparse.Namespace) -> int:
    from hydro.graph.bench import main_json

    print(main_json(args.scenario, args.realtime_seconds, args.lockstep_seconds))
    return 0
