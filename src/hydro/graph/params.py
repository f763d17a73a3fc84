"""``hydro graph params SCENARIO --out DIR``: the scenario's node parameter files, for any ROS user.

One ``--params-file`` per node, keyed ``/**`` (it applies to the node under any name and namespace), and the
command line that starts each node: ``ros2 run PKG EXE --ros-args …`` on a ROS 2 install, and the same
arguments after ``install/PKG/lib/PKG/EXE`` here (the PyPI wheels have no ``ros2`` CLI). These are the files
and arguments ``hydro run --graph`` starts the nodes with (:class:`hydro.graph.processes.NodeSpec`).

For an external driver (the default: bring-up on hardware) the nodes are the controllers of
:mod:`hydro.graph.external` (start pose from the first sample, the driver's clock, its encoder resolution)
and the recorder; the driver is the user's. ``--driver sim`` adds ``hydro_sim``'s file and line.
"""

from __future__ import annotations

import shlex
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path

import yaml

from hydro import topics
from hydro.graph import external
from hydro.graph.compose import REALTIME_PRIORITY, graph_for
from hydro.graph.processes import NodeSpec, executable_path
from hydro.graph.run import robot_state_node
from hydro.scenario.spec import load_scenario

RECORDER = NodeSpec("hydro_bringup", "recorder", "recorder", dict(external.RECORDER_PARAMETERS))


@dataclass(frozen=True)
class NodeLine:
    """A node's parameter file and the command lines that start it with it."""

    name: str
    params_file: Path
    ros2_run: str  #: ``ros2 run …`` on a ROS 2 install
    install: str  #: the same from this workspace's ``install/``


def bring_up_nodes(
    scenario_path: Path,
    mode: str = "realtime",
    driver: str = "external",
    namespace: str = "",
    encoder_resolution: Sequence[float] | None = None,
    realtime_priority: int = REALTIME_PRIORITY,
) -> list[NodeSpec]:
    """The nodes a user starts for ``scenario_path`` (the recorder last), in ``namespace``."""
    if driver not in external.DRIVERS:
        raise ValueError(f"--driver must be one of {external.DRIVERS}, got {driver!r}")
    ns = external.check_namespace(namespace)
    scenario = load_scenario(scenario_path)
    if driver == "external":
        nodes = external.controller_nodes(scenario, mode, realtime_priority, encoder_resolution)
    else:
        nodes = list(graph_for(scenario, mode, realtime_priority))
    nodes.append(robot_state_node(scenario, nodes))  # tf and the URDF, as hydro run starts it
    nodes.append(RECORDER)
    placed = []
    for node in nodes:
        remaps = dict(node.remaps)
        if ns and mode == "lockstep":
            remaps[topics.CLOCK] = f"{ns}{topics.CLOCK}"  # each graph its own clock
        parameters = dict(node.parameters)
        if node is RECORDER and ns:
            parameters["namespace_only"] = True
        placed.append(replace(node, namespace=ns, remaps=remaps, parameters=parameters))
    return placed


def write_params(nodes: Sequence[NodeSpec], out: Path) -> list[NodeLine]:
    """Write each node's parameter file into ``out``; the command line of each."""
    out.mkdir(parents=True, exist_ok=True)
    lines = []
    for node in nodes:
        path = out / f"{node.name}.yaml"
        path.write_text(yaml.safe_dump(node.parameter_file(), sort_keys=True))
        args = node.ros_args(path)
        if node.executable == "recorder":
            args += ["-p", "output:=bag"]  # a new folder per run: choose it when starting
        ros_args = shlex.join(args)
        lines.append(NodeLine(
            node.name, path, f"ros2 run {node.package} {node.executable} {ros_args}",
            f"{shlex.quote(str(_installed(node)))} {ros_args}",
        ))  # fmt: skip
    return lines


def _installed(node: NodeSpec) -> Path:
    try:
        return executable_path(node.package, node.executable)
    except LookupError:  # not built here: where colcon puts it
        return Path("install") / node.package / "lib" / node.package / node.executable
