"""A graph supervisor for tests/ros/test_supervisor.py: starts a driver and a task through
``hydro.graph.processes.Graph``, prints their pids as JSON, then waits to be killed."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from hydro.graph.processes import Graph, NodeSpec


def main() -> None:
    graph = Graph(
        [
            NodeSpec("hydro_sim", "driver", "orphan_driver", {"mode": "realtime", "realtime_priority": 20}),
            NodeSpec("hydro_control", "task", "orphan_task", {"realtime_priority": 20}),
        ],
        Path(sys.argv[1]),
    )
    graph.start()
    print(json.dumps({name: proc.pid for name, proc in graph.processes.items()}), flush=True)
    while True:
        time.sleep(1.0)


if __name__ == "__main__":
    main()
