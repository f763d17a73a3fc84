"""``hydro run SCENARIO --core [--json]``: run a scenario file in process and print its force metrics."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    parser = commands.add_parser("run", help="run a scenario file (scenarios/*.yaml) and print its metrics")
    parser.add_argument("scenario", type=Path, help="scenario YAML file (format: scenarios/README.md)")
    parser.add_argument("--core", action="store_true", help="run in process (plant + controllers, no ROS)")
    parser.add_argument("--json", action="store_true", help="print the metrics and duration_s as JSON")
    parser.add_argument("--out", type=Path, default=None, help="also write the time series (.npz)")
    parser.set_defaults(run=run_command)


def run_command(args: argparse.Namespace) -> int:
    from hydro.scenario.spec import load_scenario, run_scenario

    if not args.core:
        raise ValueError("hydro run: only --core (in process) is provided by hydro.scenario; pass --core")
    scenario = load_scenario(args.scenario)
    result = run_scenario(scenario)
    metrics: dict[str, Any] = dict(result.metrics())
    if args.out is not None:
        result.save_npz(args.out)
    if args.json:
        print(json.dumps({**metrics, "duration_s": scenario.duration}, indent=2, sort_keys=True))
        return 0
    print(f"scenario {scenario.name}: {scenario.description}")
    print(f"  simulated {scenario.duration:g} s at T = {scenario.control_period * 1e3:g} ms")
    for key, value in metrics.items():
        print(f"  {key:24s} {'—' if value is None else f'{value:.6g}'}")
    return 0
