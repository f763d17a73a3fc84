"""Several hydro nodes in one process, on one executor (fewer processes: less switching on two cores).

``composed NODE [NODE …] --ros-args --params-file FILE``, each NODE a ``package/executable`` name of
:data:`NODES`; the parameter file holds one section per node name, as for separate processes. The nodes keep
their names, topics and parameters: the graph is the same, only the process boundaries move.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable

from rclpy.node import Node

from hydro_bringup.spinning import spin_nodes

#: The node class behind each executable (``package/executable`` → ``module:Class``).
NODES: dict[str, str] = {
    "hydro_sim/driver": "hydro_sim.driver:Driver",
    "hydro_control/task": "hydro_control.task:Task",
    "hydro_control/modifier": "hydro_control.modifier:ModifierNode",
    "hydro_control/impedance_filter": "hydro_control.impedance_filter:ImpedanceFilterNode",
    "hydro_control/npi_controller": "hydro_control.npi_controller:NpiController",
    "hydro_estimation/indirect_adaptive": "hydro_estimation.indirect_adaptive:IndirectAdaptiveNode",
    "hydro_estimation/offline_identification": (
        "hydro_estimation.offline_identification:OfflineIdentificationNode"
    ),
    "hydro_bringup/recorder": "hydro_bringup.recorder:Recorder",
}


def node_class(name: str) -> Callable[[], Node]:
    """Return the node class of ``package/executable`` ``name`` in :data:`NODES` (SystemExit if unknown)."""
    if name not in NODES:
        raise SystemExit(f"composed: unknown node {name!r}; known: {', '.join(NODES)}")
    module, _, cls = NODES[name].partition(":")
    factory: Callable[[], Node] = getattr(importlib.import_module(module), cls)
    return factory


def main(args: list[str] | None = None) -> None:
    """Run the nodes named on the command line in one process until shutdown."""
    argv = sys.argv[1:] if args is None else list(args)
    split = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    names, ros_args = argv[:split], argv[split:]
    if not names:
        raise SystemExit("composed: name at least one node (package/executable)")
    spin_nodes([node_class(n) for n in names], ["composed", *ros_args])


if __name__ == "__main__":
    main()
