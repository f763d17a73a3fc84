"""``hydro bench wire``: what one chain message costs to encode and decode.

The nodes' codec is timed beside rosbags' and rclpy's.

The bench times the nodes' own codec and rclpy, so it runs in ``hydro_bringup``, as its ``wire_bench``
executable (:mod:`hydro_bringup.wire_bench`: what is timed and how), started by :func:`run_bench`
(:mod:`hydro.bench.tools`); the core imports no node package.
"""

from __future__ import annotations

from hydro.bench.tools import run_node_tool


def run_bench(runs: int, calls: int) -> int:
    """``hydro bench wire --runs runs --calls calls``: the JSON on stdout; the exit code of the bench."""
    return run_node_tool("wire_bench", ["--runs", str(runs), "--calls", str(calls)])
