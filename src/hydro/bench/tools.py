"""The benchmarks that run in a node package, started as its executables.

They are started the way the graph's nodes are (:func:`hydro.graph.processes.executable_path`), so the core
imports no node package (docs/architecture.md).
"""

from __future__ import annotations

import subprocess
from collections.abc import Sequence

from hydro.graph.processes import executable_path


def run_node_tool(executable: str, argv: Sequence[str]) -> int:
    """Run ``hydro_bringup``'s ``executable`` with ``argv``; return its exit code.

    Its stdout and stderr are this process's.
    """
    return subprocess.run([str(executable_path("hydro_bringup", executable)), *argv], check=False).returncode
