"""``hydro calibrate``: the plant's figures, measured by running it.

The plant's real-time factor and step accuracy are ``hydro bench plant`` (:mod:`hydro.bench.cli`).

The plant is imported when a command runs (``hydro --help`` imports every command module; a measured
start-up cost of 0.6 s for the plant's modules, median of 5 on the 2-core VM at load average 15, CPU
time).
"""

from __future__ import annotations

import argparse
import json
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    """Add the ``calibrate`` command to ``commands``."""
    calibrate = commands.add_parser("calibrate", help="measure the plant's characteristic figures")
    calibrate.add_argument("--json", action="store_true", help="print JSON (the only format)")
    calibrate.add_argument("--params", default=None, help="plant parameter file (default: unimate.yaml)")
    calibrate.set_defaults(run=_calibrate)


def _calibrate(args: argparse.Namespace) -> int:
    from hydro.plant.calibrate import calibrate
    from hydro.plant.params import load_params

    print(json.dumps(calibrate(load_params(args.params)), indent=2))
    return 0
