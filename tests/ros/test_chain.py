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
from conftest import Spinner, call_service, probe_qos, shutdown_rclpy, wait_until

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
PERIODS = 150  #: the chain must run at least 100 periods; the force comparison covers these
STARTUP_S = 90.0  #: generous: five processes load their numba caches on two shared cores


class Probe:
    """A test-side node recording the chain's first samples per stamp, spun by a thread of its own.

    It records only until it holds what the tests compare (:meth:`stop_recording`): a chain running flat out
    into a test process's readers for the whole module (~2 000 messages/s) was what made that process lose
    service responses (every one, from some point on).
    """

    def __init__(self) -> None:
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from hydro_bringup.messages import force_from
        from rclpy.node import Node

        from hydro import topics

        rclpy.init()
        self.node = Node("chain_probe")
        self.force: dict[int, float] = {}
        self.commands: dict[int, list[float]] = {}

        def on_wrench(data: bytes) -> None:
            stamped = force_from(self.node, data)
            if stamped is not None:
                self.force.setdefault(stamped[0], stamped[1])

        # raw bytes through the nodes' own codec: cheap enough to keep up with the lockstep chain
        self._subscriptions = [
            self.node.create_subscription(WrenchStamped, topics.WRENCH, on_wrench, probe_qos(), raw=True),
            self._command_subscription(probe_qos()),
        ]
        self.spinner = Spinner(self.node).start()

    def _command_subscription(self, qos: Any) -> Any:
        from hydro_bringup.messages import valve_command_from
        from hydro_msgs.msg import ValveCommand

        from hydro import topics

        def on_command(data: bytes) -> None:
            stamped = valve_command_from(self.node, data)
            if stamped is not None:
                self.commands.setdefault(stamped[0], [float(v) for v in stamped[1]])

        return self.node.create_subscription(ValveCommand, topics.VALVE_COMMAND, on_command, qos, raw=True)

    def stop_recording(self) -> None:
        with self.spinner.paused():
            for subscription in self._subscriptions:
                self.node.destroy_subscription(subscription)
        self._subscriptions.clear()

    def new_commands(self, count: int, timeout: float) -> bool:
        """Whether ``count`` valve commands newer than any recorded arrive within ``timeout`` [s] (a fresh
        volatile subscription: the chain still closing the loop now)."""
        from rclpy.qos import QoSProfile, ReliabilityPolicy

        newest = max(self.commands)
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        with self.spinner.paused():
            subscription = self._command_subscription(qos)

        def heard() -> bool:  # list(): a snapshot, the spinner thread adds to the dict meanwhile
            return sum(s > newest for s in list(self.commands)) >= count

        try:
            return wait_until(heard, timeout, self.spin)
        finally:
            with self.spinner.paused():
                self.node.destroy_subscription(subscription)

    spin = staticmethod(Spinner.wait)

    def call(self, service_type: Any, name: str, request: Any, timeout: float = 60.0) -> Any:
        return call_service(self.node, service_type, name, request, timeout)

    def close(self) -> None:

        self.spinner.stop()
        self.node.destroy_node()
        shutdown_rclpy()


@pytest.fixture(scope="module")
def scenario() -> Any:
    from hydro.base.clock import CONTROL_PERIOD
    from hydro.scenario.spec import load_scenario

    return load_scenario(ROOT / "scenarios" / "benchmark.yaml").with_(duration=PERIODS * CONTROL_PERIOD)


@pytest.fixture(scope="module")
def chain(scenario: Any, tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[Any, Probe]]:
    from hydro.graph.compose import graph_for
    from hydro.graph.processes import Graph

    probe = Probe()
    graph = Graph(graph_for(scenario, "lockstep"), tmp_path_factory.mktemp("chain"))
    try:
        graph.start()
        running = wait_until(
            lambda: len(probe.commands) >= PERIODS and len(probe.force) >= PERIODS, STARTUP_S, probe.spin
        )
        probe.stop_recording()
        assert running, f"only {len(probe.commands)} commands; failed: {graph.failed()}\n" + "\n".join(
            f"--- {n}\n{graph.log_text(n)[-2000:]}" for n in graph.processes
        )
        yield graph, probe
    finally:
        try:
            probe.close()  # before the graph stops (docs/conventions.md, "Probes go before the graph …")
        finally:
            graph.stop()


def test_every_node_of_the_chain_starts_from_the_ament_index(chain: tuple[Any, Probe]) -> None:
    graph, probe = chain
    assert graph.failed() == {}
    expected = {spec.name for spec in graph.nodes}
    # node names travel in their own discovery messages, apart from the topics' endpoints: the chain can be
    # running before the probe has heard every name
    seen = wait_until(lambda: expected <= set(probe.node.get_node_names()), STARTUP_S, probe.spin)
    assert seen, (expected, probe.node.get_node_names())


def test_lockstep_chain_answers_every_period_once_in_order(chain: tuple[Any, Probe]) -> None:
    _, probe = chain
    period_ns = 2_000_000
    stamps = sorted(probe.commands)[:PERIODS]
    assert stamps == [k * period_ns for k in range(PERIODS)]  # no sample skipped, none answered twice
    u = np.array([probe.commands[s] for s in stamps])
    assert np.all(np.abs(u) <= 3.0)  # the controllers saturate their own output


def test_lockstep_graph_force_equals_the_in_process_run(chain: tuple[Any, Probe], scenario: Any) -> None:
    """Issue 6 target: the force trace of ``hydro run --core`` within 1e-6 N (same floats, same order)."""
    from hydro.loops.build import run_scenario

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
    assert probe.new_commands(20, STARTUP_S)  # still closing the loop
    assert graph.failed() == {}
