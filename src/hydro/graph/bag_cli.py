"""``hydro bag repair`` (the recording benchmarks: :mod:`hydro.bench.cli`).

The bag modules (rosbags, mcap) are imported when a command runs, so ``hydro --help`` stays fast (a
measured start-up cost: importing ``hydro.bag`` takes ~0.9 s here).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any


def register(commands: Any, groups: dict[str, Any]) -> None:
    """Add ``hydro bag repair`` to the command line's ``commands``."""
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


def run_repair(args: argparse.Namespace) -> int:
    """Repair the bag ``args.bag`` and print what was done (as JSON with ``--json``); return 0."""
    from hydro.bag import repair_bag

    result = repair_bag(args.bag, keep_damaged=not args.discard_damaged)
    if args.json:
        print(json.dumps(result.as_dict(), sort_keys=True))
        return 0
    d = result.as_dict()
    what = {
        "intact": "intact: nothing to repair",
        "metadata": "file complete; metadata.yaml rebuilt",
        "rewritten": f"file rewritten ({d['dropped_bytes']} torn bytes dropped); metadata.yaml rebuilt",
    }[result.action]
    if result.corrupted_chunks:
        at = ", ".join(str(o) for o in result.corrupted_chunks)
        what += f"; {len(result.corrupted_chunks)} corrupted chunk(s) dropped (CRC; at byte {at})"
    print(
        f"{result.bag}: {what}; {d['messages']} messages, {d['duration_s']:.3f} s, {len(d['topics'])} topics"
    )
    if result.damaged is not None:
        print(f"the original file is kept as {result.damaged} (delete it once the bag reads back)")
    return 0
