"""``hydro graph params`` and ``hydro conformance`` (the graph's benchmarks: :mod:`hydro.bench.cli`).

``hydro graph params`` writes the nodes' parameter files and command lines for bring-up;
``hydro conformance`` runs the driver conformance checks against any command.

The graph modules are imported when the command runs (``hydro --help`` imports every command module; a
measured start-up cost of 1.0 s for the graph bench with rosbags and the graph runner, median of 5 on the
2-core VM at load average 15, CPU time).
"""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    """Add ``hydro graph params`` (to the ``graph`` group) and ``hydro conformance`` to the command line."""
    params = groups["graph"].add_parser(
        "params", help="one --params-file per node (keyed /**) and each node's ros2 run line"
    )
    params.add_argument("scenario", type=Path, help="scenario YAML file (format: scenarios/README.md)")
    params.add_argument("--out", type=Path, required=True, help="folder for the parameter files")
    params.add_argument("--mode", choices=("lockstep", "realtime"), default="realtime", help="clock mode")
    params.add_argument(
        "--driver",
        choices=("external", "sim"),
        default="external",
        help="external (yours) or sim (hydro_sim)",
    )
    params.add_argument("--namespace", default="", help="ROS namespace of every node (default: the root)")
    params.add_argument(
        "--encoder-resolution", type=float, nargs=3, default=None, metavar=("J1", "J2", "J3"),
        help="the driver's encoder resolution [rad rad m] (default: the plant file's)",
    )  # fmt: skip
    params.add_argument("--json", action="store_true", help="print the files and lines as JSON")
    params.set_defaults(run=run_params)

    conformance = commands.add_parser(
        "conformance", help="the driver conformance checks (docs/driver.md) against any command"
    )
    conformance.add_argument(
        "--driver",
        required=True,
        help='the command line that starts the driver, e.g. "ros2 run my_arm driver"',
    )
    conformance.add_argument("--lockstep", action="store_true", help="also the simulated-time checks")
    conformance.add_argument("--json", action="store_true", help="one entry per check with its figures")
    conformance.set_defaults(run=run_conformance_command)


def run_params(args: argparse.Namespace) -> int:
    """Write one parameter file per node and print each node's command lines (or JSON); return 0."""
    import json

    from hydro.graph.external import check_encoder_resolution
    from hydro.graph.params import bring_up_nodes, write_params

    check_encoder_resolution(args.encoder_resolution)
    nodes = bring_up_nodes(args.scenario, args.mode, args.driver, args.namespace, args.encoder_resolution)
    lines = write_params(nodes, args.out)
    if args.json:
        print(json.dumps([
            {"node": n.name, "params_file": str(n.params_file), "ros2_run": n.ros2_run, "install": n.install}
            for n in lines
        ], indent=2))  # fmt: skip
        return 0
    print(f"# parameter files in {args.out}; start the nodes in any order (each waits for its inputs)")
    print("# on a ROS 2 install:")
    for n in lines:
        print(n.ros2_run)
    print("# here, from install/:")
    for n in lines:
        print(n.install)
    return 0


def run_conformance_command(args: argparse.Namespace) -> int:
    """Run the driver conformance checks and print each; return 1 if one failed or none ran, else 0."""
    import json

    from hydro.graph.conformance import run_conformance

    checks = run_conformance(args.driver, args.lockstep)
    if args.json:
        print(json.dumps([c.as_dict() for c in checks], indent=2))
    else:
        for c in checks:
            figures = ", ".join(f"{k} {v}" for k, v in c.figures.items())
            print(
                f"{c.outcome:7s} {c.name}"
                + (f" ({figures})" if figures else "")
                + (f": {c.message}" if c.message else "")
            )
        print(f"{sum(c.passed for c in checks)} of {len(checks)} checks passed")
    return 0 if checks and all(c.outcome != "failed" for c in checks) else 1
