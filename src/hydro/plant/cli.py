"""``hydro calibrate`` and ``hydro bench plant``: the plant's figures, measured by running it.

The plant is imported when a command runs (``hydro --help`` imports every command module; a measured
start-up cost of 0.6 s for the plant's modules, median of 5 on the 2-core VM at load average 15, CPU
time).
"""

from __future__ import annotations

import argparse
import json
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    calibrate = commands.add_parser("calibrate", help="measure the plant's characteristic figures")
    calibrate.add_argument("--json", action="store_true", help="print JSON (the only format)")
    calibrate.add_argument("--params", default=None, help="plant parameter file (default: unimate.yaml)")
    calibrate.set_defaults(run=_calibrate)
    bench = groups["bench"].add_parser("plant", help="plant real-time factor and step accuracy")
    bench.add_argument("--json", action="store_true", help="print JSON (the only format)")
    bench.add_argument("--params", default=None, help="plant parameter file (default: unimate.yaml)")
    bench.add_argument("--repeats", type=int, default=5, help="timed runs (median reported)")
    bench.set_defaults(run=_bench)


def _calibrate(args: argparse.Namespace) -> int:
    from hydro.plant.calibrate import calibrate
    from hydro.plant.params import load_params

    print(json.dumps(calibrate(load_params(args.params)), indent=2))
    return 0


def _bench(args: argparse.Namespace) -> int:
    from hydro.plant.bench import bench
    from hydro.plant.params import load_params

    if args.repeats < 1:
        raise ValueError(f"--repeats must be >= 1, got {args.repeats}")
    print(json.dumps(bench(load_params(args.params), repeats=args.repeats), indent=2))
    return 0
