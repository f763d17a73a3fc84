"""``hydro bag repair``, ``hydro bench bag-write``, ``hydro bench recorder-kill``.

The bag modules (rosbags, mcap) are imported when a command runs, so ``hydro --help`` stays fast (importing
``hydro.bag`` takes ~0.9 s here).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    bag = commands.add_parser("bag", help="rosbag2 bags: repair").add_subparsers(
        dest="subcommand", required=True
    )
    repair = bag.add_parser(
        "repair",
        help="make a bag whose recorder died readable: complete its MCAP file, rebuild metadata.yaml",
    )
    repair.add_argument("bag", type=Path, help="bag directory")
    repair.add_argument(
        "--discard-damaged", action="store_true", help="do not keep the original file as <file>.damaged"
    )
    repair.add_argument("--json", action="store_true", help="print the result as JSON")
    repair.set_defaults(run=run_repair)

    write = groups["bench"].add_parser(
        "bag-write", help="bag writer: messages/s before/after, flush and fsync cost"
    )
    write.add_argument("--messages", type=int, default=50_000, help="messages per flat-out run")
    write.add_argument("--runs", type=int, default=5, help="flat-out runs per writer (median reported)")
    write.add_argument("--pace-hz", type=float, default=5_000.0, help="messages/s of the paced run")
    write.add_argument("--pace-seconds", type=float, default=6.0, help="length of the paced run [s]")
    write.add_argument("--dir", type=Path, default=None, help="folder for the bags (default: system temp)")
    write.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    write.set_defaults(run=run_bench_write)

    kill = groups["bench"].add_parser("recorder-kill", help="bag seconds lost when the recorder is SIGKILLed")
    kill.add_argument("--scenario", type=Path, default=Path("scenarios/benchmark.yaml"))
    kill.add_argument("--kills", type=int, default=5, help="graphs started, one kill each (median reported)")
    kill.add_argument("--mode", choices=("realtime", "lockstep"), default="realtime")
    kill.add_argument("--seed", type=int, default=None, help="seed of the kill moments")
    kill.add_argument("--json", action="store_true", help="print JSON (default: the same, indented)")
    kill.set_defaults(run=run_bench_kill)


def run_repair(args: argparse.Namespace) -> int:
    from hydro.bag import repair_bag

    result = repair_bag(args.bag, keep_damaged=not args.discard_damaged)
    if args.json:
        print(json.dumps(result.as_dict(), sort_keys=True))
        return 0
    d = result.as_dict()
    what = {
        "intact": "intact: nothing to repair",
        "metadata": "file complete; metadata.yaml rebuilt",
        "rewritten": f"file completed ({d['dropped_bytes']} torn bytes dropped); metadata.yaml rebuilt",
    }[result.action]
    print(
        f"{result.bag}: {what}; {d['messages']} messages, {d['duration_s']:.3f} s, {len(d['topics'])} topics"
    )
    if result.damaged is not None:
        print(f"the original file is kept as {result.damaged} (delete it once the bag reads back)")
    return 0


def run_bench_write(args: argparse.Namespace) -> int:
    from hydro.bag_bench import bench_bag_write

    if args.messages < 1 or args.runs < 1 or args.pace_hz <= 0 or args.pace_seconds <= 0:
        raise ValueError("--messages, --runs, --pace-hz and --pace-seconds must be positive")
    result = bench_bag_write(args.messages, args.runs, args.pace_hz, args.pace_seconds, args.dir)
    print(json.dumps(result, indent=None if args.json else 2))
    return 0


def run_bench_kill(args: argparse.Namespace) -> int:
    import sys

    from hydro.bag_bench import recorder_kill_loss

    result = recorder_kill_loss(
        args.scenario, args.kills, args.mode, seed=args.seed, progress=lambda s: print(s, file=sys.stderr)
    )
    print(json.dumps(result, indent=None if args.json else 2))
    return 0
