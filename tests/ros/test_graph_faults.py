"""Faults in a running graph: a controller that dies trips the driver's watchdog (valves closed), and the
bag being recorded stays readable with everything up to the end."""

from __future__ import annotations

import signal
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import DEADLINE_S, release
from driver_probe import DriverProbe, stamp_ns

from hydro.graph.compose import graph_for
from hydro.graph.processes import Graph, NodeSpec
from hydro.scenario.spec import load_scenario

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
STARTUP_TIMEOUT = 120.0  # wall s: six processes load their numba caches on two shared cores


def test_killed_controller_trips_the_watchdog_and_the_bag_stays_readable(
    rclpy_session: None, tmp_path: Path
) -> None:
    from rclpy.node import Node

    from hydro.bag import read_bag_decoded

    data = yaml.safe_load((ROOT / "scenarios" / "benchmark.yaml").read_text())
    data["duration"] = 600.0
    scenario_path = tmp_path / "benchmark.yaml"
    scenario_path.write_text(yaml.safe_dump(data))
    nodes = graph_for(load_scenario(scenario_path), "realtime")
    bag = tmp_path / "bag"
    recorder = NodeSpec("hydro_bringup", "recorder", "recorder", {"output": str(bag)})
    graph = Graph([recorder, *nodes], tmp_path / "logs")
    with graph:
        node = Node("fault_probe")
        probe = DriverProbe(node)
        try:
            probe.wait_for(
                lambda: bool(probe.actuator) and bool(np.any(np.array(probe.actuator[-1].applied_voltage))),
                STARTUP_TIMEOUT,
                "the controller's first non-zero valve command applied",
            )
            graph.processes["npi_controller"].send_signal(signal.SIGKILL)
            killed_at = stamp_ns(probe.joint[-1])
            probe.wait_for(  # a sample after the kill (the one in hand may be the first command's)
                lambda: stamp_ns(probe.actuator[-1]) > killed_at
                and not np.any(np.array(probe.actuator[-1].applied_voltage)),
                DEADLINE_S,
                "valves closed",
            )
            probe.wait_for(
                lambda: (s := probe.status("watchdog")) is not None and s.level != b"\x00",
                DEADLINE_S,
                "the watchdog diagnostic",
            )
            last_seen = stamp_ns(probe.joint[-1])
        finally:
            release(node)
        # no new samples; and the driver's hand-over ends cleanly although the dead controller never
        # acknowledges: the middleware drops it 2 s after its last announcement (before: 20 s, and SIGKILL)
        assert graph.stop_node("hydro_sim") == 0, graph.log_text("hydro_sim")[-2000:]
        codes = graph.stop()  # the recorder last: it writes what its readers hold before it exits
    assert codes["recorder"] == 0, graph.log_text("recorder")
    stamps = [
        stamp_ns(msg)
        for topic, _t, msg in read_bag_decoded(bag, ["/joint_states"])
        if topic == "/joint_states"
    ]
    # recording went on after the controller died, up to the samples the probe saw with the valves closed
    assert stamps and max(stamps) >= last_seen > killed_at
