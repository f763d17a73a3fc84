"""The controller chain as real processes: driver → task → modifier → impedance filter → NPI controller.

One lockstep graph of the thesis benchmark (``scenarios/benchmark.yaml``: indirect adaptive, 1000 N on
70 000 N/m) is started once for the module through the ament index (``hydro.graph.compose.graph_for``).
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import call_service, probe_qos, wait_until

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
PERIODS = 150  #: the chain must run at least 100 periods; the force comparison covers these
STARTUP_S = 90.0  #: generous: five processes load their numba caches on two shared cores


class Probe:
    """A test-side node recording the chain's topics per stamp."""

    def __init__(self) -> None:
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from hydro_bringup.plumbing import stamp_ns
        from hydro_msgs.msg import ValveCommand
        from rclpy.node import Node

        from hydro import topics

        rclpy.init()
        self.node = Node("chain_probe")
        self.force: dict[int, float] = {}
        self.commands: dict[int, list[float]] = {}
        self.node.create_subscription(
            WrenchStamped, topics.WRENCH,
            lambda m: self.force.setdefault(stamp_ns(m.header), m.wrench.force.z), probe_qos(),
        )  # fmt: skip
        self.node.create_subscription(
            ValveCommand, topics.VALVE_COMMAND,
            lambda m: self.commands.setdefault(stamp_ns(m.header), list(m.voltage)), probe_qos(),
        )  # fmt: skip

    def spin(self) -> None:
        import rclpy

        rclpy.spin_once(self.node, timeout_sec=0.05)

    def call(self, service_type: Any, name: str, request: Any, timeout: float = 20.0) -> Any:
        return call_service(self.node, service_type, name, request, timeout)

    def close(self) -> None:
        import rclpy

        self.node.destroy_node()
        rclpy.shutdown()


@pytest.fixture(scope="module")
def scenario() -> Any:
    from hydro.scenario.spec import load_scenario

    return load_scenario(ROOT / "scenarios" / "benchmark.yaml").with_(duration=PERIODS * 0.002)


@pytest.fixture(scope="module")
def chain(scenario: Any, tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Probe]]:
    from hydro.graph.compose import graph_for
    from hydro.graph.processes import Graph

    probe = Probe()
    graph = Graph(graph_for(scenario, "lockstep"), tmp_path_factory.mktemp("chain"))
    try:
        graph.start()
        running = wait_until(lambda: len(probe.commands) >= PERIODS, STARTUP_S, probe.spin)
        assert running, f"only {len(probe.commands)} commands; failed: {graph.failed()}\n" + "\n".join(
            f"--- {n}\n{graph.log_text(n)[-2000:]}" for n in graph.processes
        )
        yield graph, probe
    finally:
        graph.stop()
        probe.close()


def test_every_node_of_the_chain_starts_from_the_ament_index(chain: tuple[Any, Probe]) -> None:
    graph, probe = chain
    assert graph.failed() == {}
    names = set(probe.node.get_node_names())
    assert {spec.name for spec in graph.nodes} <= names, names


def test_lockstep_chain_answers_every_period_once_in_order(chain: tuple[Any, Probe]) -> None:
    _, probe = chain
    period_ns = 2_000_000
    stamps = sorted(probe.commands)[:PERIODS]
    assert stamps == [k * period_ns for k in range(PERIODS)]  # no sample skipped, none answered twice
    u = np.array([probe.commands[s] for s in stamps])
    assert np.all(np.abs(u) <= 3.0)  # the controllers saturate their own output (COMMON.md)


def test_lockstep_graph_force_equals_the_in_process_run(chain: tuple[Any, Probe], scenario: Any) -> None:
    """Issue 6 target: the force trace of ``hydro run --core`` within 1e-6 N (same floats, same order)."""
    from hydro.scenario.core import run_scenario

    _, probe = chain
    core = run_scenario(scenario)
    graph_force = np.array([probe.force[k * 2_000_000] for k in range(PERIODS)])
    assert np.max(np.abs(graph_force - core.f[:PERIODS])) <= 1e-6
    assert core.f[PERIODS - 1] > 100.0  # the comparison covers the loading transient, not just rest


def test_refused_parameter_change_keeps_the_controller_running_on_its_old_value(
    chain: tuple[Any, Probe],
) -> None:
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParametersAtomically

    graph, probe = chain

    def set_atomically(node: str, name: str, value: ParameterValue) -> Any:
        request = SetParametersAtomically.Request(parameters=[Parameter(name=name, value=value)])
        return probe.call(SetParametersAtomically, f"/{node}/set_parameters_atomically", request).result

    negative = ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=-1.0)
    refused = set_atomically("npi_controller", "joint_2.k_p", negative)
    assert not refused.successful and refused.reason
    bad_law = ParameterValue(
        type=ParameterType.PARAMETER_STRING_ARRAY, string_array_value=["npi", "pid", "npi"]
    )
    refused_law = set_atomically("npi_controller", "laws", bad_law)
    assert not refused_law.successful and "law must be one of" in refused_law.reason
    values = probe.call(
        GetParameters, "/npi_controller/get_parameters", GetParameters.Request(names=["joint_2.k_p", "laws"])
    ).values
    assert values[0].double_value == 950.0 and list(values[1].string_array_value) == ["npi"] * 3
    before = len(probe.commands)
    assert wait_until(lambda: len(probe.commands) >= before + 20, 30.0, probe.spin)  # still closing the loop
    assert graph.failed() == {}
