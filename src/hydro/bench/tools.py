"""The benchmarks that run in a node package, started as its executables.

They are started the way the graph's nodes are (:func:`hydro.graph.processes.executable_path`), so the core
imports no node package (docs/architecture.md).
"""

from __future__ import annotations

import subprocess
from collections.abc import Sequence

from hydro.graph.processes import executable_path

#: How long a node tool interrupted by Ctrl-C is given to stop its graph [s]: a graph's nodes get 15 s,
#: its recorder 60 s more (hydro.graph.processes.Graph.stop).
STOP_S = 90.0


def run_node_tool(executable: str, argv: Sequence[str]) -> int:
    """Run ``hydro_bringup``'s ``executable`` with ``argv``; return its exit code.

    Its stdout and stderr are this process's. On Ctrl-C (which the tool gets too: the same process group)
    it is given :data:`STOP_S` to stop its graph, then killed.
    """
    tool = subprocess.Popen([str(executable_path("hydro_bringup", executable)), *argv])
    try:
        return tool.wait()
    except KeyboardInterrupt:
        try:
            return tool.wait(STOP_S)
        except subprocess.TimeoutExpired:
            tool.kill()
            return tool.wait()
