"""The driver restarts, the graph resumes (docs/graph.md, "Driver restart").

A realtime benchmark graph at the realtime bench's T = 5 ms: hydro_sim is SIGKILLed in regulation and
started again; the restarted driver's start gate opens on the readers the graph keeps, every controller
takes its first sample as a new start (hold where the arm is, nothing stored applied), the valves apply
commands again, and the force rises as a fresh start's — no more than test_faults.py's late-NPI start
allows (START_MARGIN_N, same reasoning) — with no latched stop.
"""

from __future__ import annotations

import signal
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import Spinner, probe_qos, shutdown_rclpy, wait_until
from test_faults import EVENT_S, START_MARGIN_N, START_S, STARTUP_S

pytestmark = pytest.mark.ros
ROOT = Path(__file__).resolve().parents[2]
#: Simulated seconds the first driver runs after its first applied command before it is killed: through
#: the benchmark's approach, first peak and first hunt (START_S), into regulation.
KILL_AFTER_S = START_S + 1.0
#: A stream's stamp that goes back by more than this is the restarted driver's (hydro_sim counts from 0).
BACK_NS = 1_000_000_000


class Streams:
    """Per-stamp records of one topic, a new driver's in a new epoch (its stamps from 0 again: one writer
    per topic at a time, in order, so a stamp that goes back is the next driver's)."""

    def __init__(self) -> None:
        self.epochs: list[dict[int, Any]] = [{}]
        self._newest = -1

    def add(self, t_ns: int, value: Any) -> None:
        if t_ns < self._newest - BACK_NS:
            self.epochs.append({})
            self._newest = t_ns
        elif len(self.epochs) > 1 and t_ns > self._newest + BACK_NS:
            return  # the driver before, late (a realtime hydro_sim's stamps never jump a second ahead)
        self._newest = max(self._newest, t_ns)
        self.epochs[-1].setdefault(t_ns, value)

    def epoch(self, n: int) -> dict[int, Any]:
        return dict(self.epochs[n]) if n < len(self.epochs) else {}


class RestartProbe:
    """The driver's force, applied voltages and safety states, each by driver (epoch)."""

    def __init__(self) -> None:
        import rclpy
        from geometry_msgs.msg import WrenchStamped
        from hydro_bringup import wire
        from hydro_bringup.messages import force_from
        from hydro_bringup.stamp_sync import stamp_ns
        from hydro_msgs.msg import ActuatorState, SafetyState
        from rclpy.node import Node
        from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

        from hydro import topics

        rclpy.init()
        self.node = Node("restart_probe")
        self.force, self.applied, self.safety = Streams(), Streams(), Streams()

        def on_wrench(data: bytes) -> None:
            if (got := force_from(self.node, data)) is not None:
                self.force.add(got[0], got[1])

        def on_actuator(data: bytes) -> None:
            msg = wire.decode(wire.ACTUATOR_STATE, data)
            self.applied.add(stamp_ns(msg.header), msg.applied_voltage.tolist())

        def on_safety(msg: Any) -> None:
            self.safety.add(stamp_ns(msg.header), msg)

        latched = QoSProfile(
            depth=100, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
        )
        n = self.node
        n.create_subscription(WrenchStamped, topics.WRENCH, on_wrench, probe_qos(), raw=True)
        n.create_subscription(ActuatorState, topics.ACTUATOR_STATES, on_actuator, probe_qos(), raw=True)
        n.create_subscription(SafetyState, topics.SAFETY_STATE, on_safety, latched)
        self.spinner = Spinner(self.node, events=True).start()

    spin = staticmethod(Spinner.wait)

    def newest(self, epoch: int) -> int:
        return max(self.force.epoch(epoch), default=-1)

    def first_applied(self, epoch: int) -> int | None:
        """Stamp of the first sample whose period applied a command (any valve not at 0 V)."""
        return min((s for s, v in self.applied.epoch(epoch).items() if np.any(v)), default=None)

    def close(self) -> None:
        self.spinner.stop()
        self.node.destroy_node()
        shutdown_rclpy()


def test_a_restarted_driver_is_a_new_start_and_the_graph_resumes(
    tmp_path: Path, record_property: Callable[[str, object], None]
) -> None:
    """With the re-initialisation disabled (the nodes detect the restart and keep their state), the
    controllers ignore the new driver's stamps until they pass the old ones, then resume from the stored
    integrators and references: no applied command within the deadline, or a peak far beyond a fresh
    start's (1435 N in the issue)."""
    from dataclasses import replace

    from hydro import topics
    from hydro.bench.graph import REALTIME_PERIOD_S
    from hydro.graph.compose import graph_for, kept_readers, start_gate
    from hydro.graph.processes import Graph
    from hydro.loops.build import run_scenario
    from hydro.scenario.spec import load_scenario

    benchmark = load_scenario(ROOT / "scenarios" / "benchmark.yaml")
    scenario = benchmark.with_(duration=600.0, control_period=REALTIME_PERIOD_S)
    nodes = graph_for(scenario, "realtime")
    # the gate as `hydro run` sets it: the readers the graph keeps (not the filter's joint states, dropped
    # after its first sample), and this probe's
    gate = dict(entry.rsplit("=", 1) for entry in start_gate(nodes, "realtime", recorder=False))
    for topic in (topics.WRENCH, topics.ACTUATOR_STATES):
        gate[topic] = str(int(gate[topic]) + 1)
    gated = {
        "expected_subscribers": kept_readers(nodes)[topics.JOINT_STATES],
        "start_gate": [f"{t}={c}" for t, c in gate.items()],
    }
    nodes = [replace(n, parameters={**n.parameters, **gated}) if n.name == "hydro_sim" else n for n in nodes]
    driver = next(n for n in nodes if n.name == "hydro_sim")
    probe = RestartProbe()
    try:
        with Graph(nodes, tmp_path) as graph:
            commanded = lambda: probe.first_applied(0) is not None  # noqa: E731
            assert wait_until(commanded, STARTUP_S, probe.spin), graph.failed()
            started = probe.first_applied(0)
            assert started is not None
            kill_at = started + round(KILL_AFTER_S * 1e9)
            assert wait_until(lambda: probe.newest(0) >= kill_at, EVENT_S, probe.spin), graph.failed()
            graph.processes["hydro_sim"].send_signal(signal.SIGKILL)
            assert graph.processes["hydro_sim"].wait(timeout=EVENT_S) == -signal.SIGKILL
            graph.start_node(driver)  # the same driver again: its clock from t_0 = 0, the arm at its start
            applied = lambda: probe.first_applied(1) is not None  # noqa: E731
            assert wait_until(applied, STARTUP_S, probe.spin), (graph.failed(), _logs(graph))
            resumed = probe.first_applied(1)
            assert resumed is not None
            end = resumed + round(START_S * 1e9)
            assert wait_until(lambda: probe.newest(1) >= end, EVENT_S, probe.spin), graph.failed()
            assert graph.failed() == {}, graph.failed()
            said = {n.name: graph.log_text(n.name) for n in nodes if n.name != "hydro_sim"}
    finally:
        probe.close()
    first_sample = min(probe.force.epoch(1))
    force = [f for s, f in probe.force.epoch(1).items() if resumed <= s <= end]
    fresh = [f for s, f in probe.force.epoch(0).items() if started <= s <= started + round(START_S * 1e9)]
    stops = [s.reason for e in (0, 1) for s in probe.safety.epoch(e).values() if s.latched]
    loop = run_scenario(benchmark.with_(duration=START_S, control_period=REALTIME_PERIOD_S))
    peak, loop_peak = max(force), float(np.max(loop.f))
    record_property("peak_force_after_restart_n", round(peak, 1))
    record_property("peak_force_first_start_n", round(max(fresh), 1))
    record_property("in_process_peak_force_n", round(loop_peak, 1))
    record_property("resume_s", round((resumed - first_sample) * 1e-9, 3))  # first sample → first command
    assert stops == [], stops
    # every controller took the new driver's first sample as a new start, and said why
    assert all("the driver restarted" in text for text in said.values()), {
        n: text[-1500:] for n, text in said.items() if "the driver restarted" not in text
    }
    assert peak <= loop_peak + START_MARGIN_N, (
        f"peak {peak:.1f} N after the restart, in process {loop_peak:.1f} N, "
        f"the first start {max(fresh):.1f} N"
    )


def _logs(graph: Any) -> dict[str, str]:
    return {name: graph.log_text(name)[-1500:] for name in graph.processes}
