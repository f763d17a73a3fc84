"""Each node against hand-made inputs: bad messages are dropped, stale inputs are reported and made safe,
duplicate stamps re-publish without stepping, bad parameters are refused, the estimators publish.

The nodes run as real processes started through the ament index, each on its own remapped topics (so one
module-wide graph serves every test and the nodes cannot feed each other).
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterator
from typing import Any

import numpy as np
import pytest
from conftest import DEADLINE_S, call_service, probe_qos, shutdown_rclpy, wait_matched, wait_until

pytestmark = pytest.mark.ros
STARTUP_S = 90.0
T_NS = 2_000_000
Q = [0.0, 0.1, 1.3]
STALE_S = 0.3
PIN_STALE_S = 30.0


def _remaps(prefix: str, names: tuple[str, ...]) -> dict[str, str]:
    return {name: f"{prefix}/{name.split('/')[-1]}" for name in names}


def _specs() -> list[Any]:
    from hydro import topics as t
    from hydro.graph.processes import NodeSpec

    return [
        NodeSpec("hydro_control", "npi_controller", "npi_controller", {"stale_timeout": STALE_S},
                 _remaps("npi", (t.JOINT_STATES, t.JOINT_SETPOINT, t.VALVE_COMMAND, t.DIAGNOSTICS))),
        NodeSpec("hydro_control", "impedance_filter", "impedance_filter", {},
                 _remaps("flt", (t.POSITION_REFERENCE, t.JOINT_STATES, t.WRENCH, t.JOINT_SETPOINT))),
        NodeSpec("hydro_estimation", "indirect_adaptive", "indirect_adaptive", {"takeover_wait": 0.0},
                 _remaps("ind", (t.TASK_REFERENCE, t.JOINT_STATES, t.WRENCH, t.POSITION_REFERENCE,
                                 t.ENVIRONMENT_ESTIMATE))),
        NodeSpec("hydro_estimation", "offline_identification", "offline_identification",
                 {"identify_on_start": False, "takeover_wait": 0.0},
                 _remaps("off", (t.TASK_REFERENCE, t.JOINT_STATES, t.WRENCH, t.POSITION_REFERENCE,
                                 t.ENVIRONMENT_ESTIMATE))),
        NodeSpec("hydro_control", "task", "task", {"mode": "joint", "benchmark": "large_step_ramp"},
                 _remaps("tsk", (t.JOINT_STATES, t.JOINT_SETPOINT))),
        # an NPI whose set-point is pinned to its first publisher (a claim that outlasts a loaded machine's
        # pauses between the test's messages: the claim's silence is the stale timeout)
        NodeSpec("hydro_control", "npi_controller", "npi_pinned", {"stale_timeout": PIN_STALE_S},
                 _remaps("pin", (t.JOINT_STATES, t.JOINT_SETPOINT, t.VALVE_COMMAND, t.DIAGNOSTICS))),
        # an NPI as a lockstep graph runs it: no 0 V while an input is stale (hydro.graph.compose.graph_for)
        NodeSpec("hydro_control", "npi_controller", "npi_lockstep", {"stale_timeout": STALE_S,
                 "stale_hold": False},
                 _remaps("lck", (t.JOINT_STATES, t.JOINT_SETPOINT, t.VALVE_COMMAND, t.DIAGNOSTICS))),
        # a filter whose driver never says anything: its own safety_state, on which nothing is published
        NodeSpec("hydro_control", "impedance_filter", "filter_unheard", {},
                 _remaps("unh", (t.POSITION_REFERENCE, t.JOINT_STATES, t.WRENCH, t.JOINT_SETPOINT,
                                 t.SAFETY_STATE, t.DIAGNOSTICS))),
    ]  # fmt: skip


class Bench:
    """The test's node: publishers of hand-made samples and recorders of every output, by topic."""

    def __init__(self) -> None:
        import rclpy
        from diagnostic_msgs.msg import DiagnosticArray
        from hydro_msgs.msg import CartesianReference, EnvironmentEstimate, JointSetpoint, ValveCommand
        from rclpy.node import Node

        rclpy.init()
        self.node = Node("input_bench")
        self.received: dict[str, list[Any]] = {}
        self._pubs: dict[str, Any] = {}
        for topic, kind in (
            ("npi/valve_command", ValveCommand), ("npi/diagnostics", DiagnosticArray),
            ("flt/joint_setpoint", JointSetpoint), ("ind/position_reference", CartesianReference),
            ("tsk/joint_setpoint", JointSetpoint),
            ("ind/environment_estimate", EnvironmentEstimate),
            ("unh/joint_setpoint", JointSetpoint), ("unh/diagnostics", DiagnosticArray),
            ("pin/valve_command", ValveCommand), ("pin/diagnostics", DiagnosticArray),
            ("lck/valve_command", ValveCommand), ("lck/diagnostics", DiagnosticArray),
        ):  # fmt: skip
            self.received[topic] = []
            self.node.create_subscription(
                kind, topic, lambda m, t=topic: self.received[t].append(m), probe_qos()
            )
        self._running = self._driver_running()

    def _driver_running(self) -> Any:
        """The driver's side of the nodes' safety: one transient-local state, stamped 0, saying the valves
        apply commands (a node that hears none holds from the margin on: hydro.safety.hold.Freeze)."""
        from hydro_bringup.messages import safety_state_msg
        from hydro_bringup.qos import SAFETY_QOS
        from hydro_msgs.msg import SafetyState

        from hydro import topics
        from hydro.safety.limits import SafetyConfig
        from hydro.safety.valves import SafetyStatus

        publisher = self.node.create_publisher(SafetyState, topics.SAFETY_STATE, SAFETY_QOS)
        running = SafetyStatus(valves_closed=False, cause="", reason="applying commands")
        publisher.publish(safety_state_msg(0, running, SafetyConfig()))
        return publisher

    def publish(self, topic: str, msg: Any) -> None:
        from hydro_bringup.qos import CHAIN_QOS

        if topic not in self._pubs:
            publisher = self.node.create_publisher(type(msg), topic, CHAIN_QOS)
            # the node's reader is volatile: a sample sent before the match would never reach it
            wait_matched(publisher, 1, STARTUP_S, self.spin)
            self._pubs[topic] = publisher
        self._pubs[topic].publish(msg)

    def spin(self) -> None:
        import rclpy

        rclpy.spin_once(self.node, timeout_sec=0.02)

    def stamps(self, topic: str) -> list[int]:
        from hydro_bringup.stamp_sync import stamp_ns

        return [stamp_ns(m.header) for m in self.received[topic]]

    def wait_for_stamp(self, topic: str, t_ns: int, timeout: float = DEADLINE_S) -> bool:
        return wait_until(lambda: t_ns in self.stamps(topic), timeout, self.spin)

    def subscribers_ready(self, topics: list[str]) -> bool:
        return all(self.node.count_subscribers(t) > 0 for t in topics)

    def call(self, service_type: Any, name: str, request: Any, timeout: float = 60.0) -> Any:
        return call_service(self.node, service_type, name, request, timeout)

    def close(self) -> None:

        self.node.destroy_node()
        shutdown_rclpy()


@pytest.fixture(scope="module")
def bench(tmp_path_factory: pytest.TempPathFactory) -> Iterator[Bench]:
    from hydro.graph.processes import Graph

    b = Bench()
    graph = Graph(_specs(), tmp_path_factory.mktemp("nodes"))
    inputs = ["npi/joint_setpoint", "flt/wrench", "ind/wrench", "off/wrench", "tsk/joint_states"]
    inputs += ["unh/wrench", "pin/joint_setpoint", "lck/joint_setpoint"]
    try:
        graph.start()
        assert wait_until(lambda: b.subscribers_ready(inputs), STARTUP_S, b.spin), graph.failed()
        b.graph = graph  # type: ignore[attr-defined]
        yield b
        assert graph.failed() == {}, {n: graph.log_text(n)[-2000:] for n in graph.failed()}
    finally:
        try:
            b.close()  # before the graph stops (docs/conventions.md, "Probes go before the graph they watch")
        finally:
            graph.stop()


# -- message builders ---------------------------------------------------------------------------------------
def joint_state(k: int, q: list[float] = Q) -> Any:
    from hydro_bringup.stamp_sync import set_stamp
    from sensor_msgs.msg import JointState

    msg = JointState(
        name=["joint_1", "joint_2", "joint_3"], position=list(q), velocity=[0.0] * 3, effort=[0.0] * 3
    )
    set_stamp(msg.header, k * T_NS)
    return msg


def wrench(k: int, force: float) -> Any:
    from geometry_msgs.msg import WrenchStamped
    from hydro_bringup.stamp_sync import set_stamp

    msg = WrenchStamped()
    set_stamp(msg.header, k * T_NS, "force_sensor")
    msg.wrench.force.z = force
    return msg


def reference(k: int, position: list[float], f_r: float) -> Any:
    """A typed CartesianReference (the nodes read raw bytes: this checks they understand a typed peer)."""
    from geometry_msgs.msg import Vector3
    from hydro_bringup.stamp_sync import set_stamp
    from hydro_msgs.msg import CartesianReference

    msg = CartesianReference(position=Vector3(x=position[0], y=position[1], z=position[2]))
    msg.force.z = -f_r
    set_stamp(msg.header, k * T_NS)
    return msg


def setpoint(k: int, theta: list[float]) -> Any:
    from hydro_bringup.stamp_sync import set_stamp
    from hydro_msgs.msg import JointSetpoint

    msg = JointSetpoint(
        name=["joint_1", "joint_2", "joint_3"],
        position=[float(v) for v in theta],
        velocity=[0.0] * 3,
        acceleration=[0.0] * 3,
    )
    set_stamp(msg.header, k * T_NS)
    return msg


def tool(q: list[float]) -> list[float]:
    from hydro.plant.kinematics import forward_kinematics

    return [float(v) for v in forward_kinematics(np.array(q), 0.15)]


# -- NPI controller --------------------------------------------------------------------------------------
def test_npi_drops_a_non_finite_joint_state_and_answers_the_next_sample(bench: Bench) -> None:
    target = [Q[0], Q[1] + 0.01, Q[2]]  # 0.57° ahead on joint 2: k_p·e = 9.5 V, saturated at 3 V
    for k in (1, 2):
        bench.publish("npi/joint_setpoint", setpoint(k, target))
        bench.publish("npi/joint_states", joint_state(k))
        assert bench.wait_for_stamp("npi/valve_command", k * T_NS)
    bench.publish("npi/joint_setpoint", setpoint(3, target))
    bench.publish("npi/joint_states", joint_state(3, [0.0, math.nan, 1.3]))
    bench.publish("npi/joint_setpoint", setpoint(4, target))
    bench.publish("npi/joint_states", joint_state(4))
    assert bench.wait_for_stamp("npi/valve_command", 4 * T_NS)
    assert 3 * T_NS not in bench.stamps("npi/valve_command")
    assert bench.received["npi/valve_command"][-1].voltage[1] == pytest.approx(3.0)


def test_a_second_set_point_publisher_is_refused_counted_and_named(bench: Bench) -> None:
    """One upstream publisher at a time: the NPI's set-point is its first publisher's; a rogue node's
    set-points (0.57° ahead on joint 2: 3 V saturated) are refused, counted on the inputs status with the
    rogue's node name, and never used — each sample is answered only once the bench's own set-point
    (where the arm is: 0 V) arrives. Without the pin the rogue's set-point, which arrives first, completes
    the sample and the command is 3 V."""
    from hydro_bringup.diagnostics import WARN
    from hydro_bringup.qos import CHAIN_QOS
    from hydro_msgs.msg import JointSetpoint
    from rclpy.node import Node

    rogue = Node("rogue_setpoints")
    try:
        publisher = rogue.create_publisher(JointSetpoint, "pin/joint_setpoint", CHAIN_QOS)
        wait_matched(publisher, 1, STARTUP_S, bench.spin)
        bench.publish("pin/joint_setpoint", setpoint(1, Q))  # the bench's first: it holds the pin
        bench.publish("pin/joint_states", joint_state(1))
        assert bench.wait_for_stamp("pin/valve_command", T_NS)

        def refused() -> int:
            counts = [
                int(v.value) for a in bench.received["pin/diagnostics"] for st in a.status
                for v in st.values if v.key == "refused_foreign_joint_setpoint"
            ]  # fmt: skip
            return max(counts, default=0)

        ahead = [Q[0], Q[1] + 0.01, Q[2]]
        for n, k in enumerate(range(2, 5), start=1):
            bench.publish("pin/joint_states", joint_state(k))
            publisher.publish(setpoint(k, ahead))
            # either the rogue's set-point is refused (the count rises) or it was used (a command for k)
            used = lambda k=k: k * T_NS in bench.stamps("pin/valve_command")  # noqa: E731
            assert wait_until(lambda n=n, used=used: refused() >= n or used(), DEADLINE_S, bench.spin)
            assert not used(), f"the rogue's set-point was used at sample {k}"
            bench.publish("pin/joint_setpoint", setpoint(k, Q))
            assert bench.wait_for_stamp("pin/valve_command", k * T_NS)
        commands = {m.header.stamp.nanosec: list(m.voltage) for m in bench.received["pin/valve_command"]}
        assert all(abs(v) < 0.1 for k in range(1, 5) for v in commands[k * T_NS]), commands
        statuses = [st for a in bench.received["pin/diagnostics"] for st in a.status]
        warned = [st.message for st in statuses if st.level == WARN and "pinned input" in st.message]
        assert warned and "rogue_setpoints" in warned[-1], warned[-3:]
    finally:
        rogue.destroy_node()


def test_npi_reports_a_stale_set_point_and_closes_the_valves(bench: Bench) -> None:
    from hydro_bringup.diagnostics import WARN

    first_stale = len(bench.received["npi/valve_command"])
    for k in range(5, 5 + 40):  # joint states keep coming, the set-point has stopped
        bench.publish("npi/joint_states", joint_state(k))
        for _ in range(3):
            bench.spin()

    def warned() -> bool:
        statuses = [s for a in bench.received["npi/diagnostics"] for s in a.status]
        return any(s.level == WARN and "joint_setpoint" in s.message for s in statuses)

    assert wait_until(warned, DEADLINE_S, bench.spin)
    closed = [m for m in bench.received["npi/valve_command"][first_stale:] if list(m.voltage) == [0.0] * 3]
    assert closed, "no 0 V command while the set-point was stale"


def test_a_lockstep_npi_answers_a_resent_sample_from_its_cache_and_never_with_a_stale_hold(
    bench: Bench,
) -> None:
    """``stale_hold`` false (the lockstep graph's NPI): while both inputs are stale it publishes no 0 V
    stamped with its last sample — a lockstep driver whose reader missed the answer to that sample would
    take the 0 V for it and step the arm one period unpowered — and the driver's re-send of the sample gets
    the cached answer (3 V saturated: 0.57° ahead on joint 2). The default NPI closes the valves instead
    (test_npi_reports_a_stale_set_point_and_closes_the_valves)."""
    from hydro_bringup.diagnostics import WARN

    ahead = [Q[0], Q[1] + 0.01, Q[2]]
    bench.publish("lck/joint_setpoint", setpoint(1, ahead))
    bench.publish("lck/joint_states", joint_state(1))
    assert bench.wait_for_stamp("lck/valve_command", T_NS)

    def stale() -> bool:
        statuses = [s for a in bench.received["lck/diagnostics"] for s in a.status]
        return any(s.level == WARN and "joint_states" in s.message for s in statuses)

    # stale for STALE_S (0.3 s): from then on a stale hold would go out every check (50 ms), before the
    # status that says so
    assert wait_until(stale, DEADLINE_S, bench.spin)
    # the driver's re-send of the sample, and the filter's cached set-point for it that it brings
    bench.publish("lck/joint_setpoint", setpoint(1, ahead))
    bench.publish("lck/joint_states", joint_state(1))
    # the re-published answer comes after every command the node sent before it (one reliable writer)
    assert wait_until(lambda: len(bench.received["lck/valve_command"]) >= 2, DEADLINE_S, bench.spin)
    commands = [(bench.stamps("lck/valve_command")[i], list(m.voltage))
                for i, m in enumerate(bench.received["lck/valve_command"])]  # fmt: skip
    assert all(t == T_NS for t, _ in commands), commands
    assert all(u[1] == pytest.approx(3.0) for _, u in commands), commands


def test_every_status_of_a_node_names_its_hardware_id(bench: Bench) -> None:
    """Each status the NPI sent (inputs, hold) carries ``hardware_id`` ``hydro/<node>``: an aggregator
    groups by it."""
    # the inputs status goes out at least once a second (hydro_bringup.inputs.Staleness)
    assert wait_until(lambda: bool(bench.received["npi/diagnostics"]), DEADLINE_S, bench.spin)
    statuses = [st for a in bench.received["npi/diagnostics"] for st in a.status]
    ids = {st.hardware_id for st in statuses}
    assert ids == {"hydro/npi_controller"}, ids


# -- impedance filter ----------------------------------------------------------------------------------------
def _filter_sample(bench: Bench, k: int, force: float) -> None:
    bench.publish("flt/position_reference", reference(k, tool(Q), 0.0))
    bench.publish("flt/wrench", wrench(k, force))
    bench.publish("flt/joint_states", joint_state(k))


def test_a_filter_that_hears_no_safety_state_holds_after_the_margin_and_says_why(bench: Bench) -> None:
    """Fail closed: until its driver's state is heard a block takes "no command applied yet" as in force
    from its first sample — it steps that sample and the margin's, then answers with the set-point in
    force (a force error would move it at every step) and says so on diagnostics. Without the rule
    (stepping until a state is heard) every sample's set-point differs."""
    from hydro.safety.hold import CLOSED_HOLD_AFTER_SAMPLES

    first = 1
    held = first + CLOSED_HOLD_AFTER_SAMPLES + 1  # the first sample held
    for k in range(first, held + 4):
        bench.publish("unh/position_reference", reference(k, tool(Q), 0.0))
        bench.publish("unh/wrench", wrench(k, 50.0))
        bench.publish("unh/joint_states", joint_state(k))
        assert bench.wait_for_stamp("unh/joint_setpoint", k * T_NS)
    answers = bench.received["unh/joint_setpoint"]
    by_stamp = {m.header.stamp.nanosec // T_NS: list(m.position) for m in answers}
    stepped = [by_stamp[k] for k in range(first, held)]
    assert all(a != b for a, b in itertools.pairwise(stepped)), stepped  # the margin steps
    assert all(by_stamp[k] == by_stamp[held - 1] for k in range(held, held + 4)), by_stamp

    def says_held() -> bool:
        return any(
            "no safety_state heard yet: held unpowered" in s.message
            for m in bench.received["unh/diagnostics"] for s in m.status
        )  # fmt: skip

    assert wait_until(says_held, DEADLINE_S, bench.spin)


def test_filter_drops_a_non_finite_wrench(bench: Bench) -> None:
    _filter_sample(bench, 1, 0.0)
    assert bench.wait_for_stamp("flt/joint_setpoint", T_NS)
    _filter_sample(bench, 2, math.nan)
    _filter_sample(bench, 3, 0.0)
    assert bench.wait_for_stamp("flt/joint_setpoint", 3 * T_NS)
    assert 2 * T_NS not in bench.stamps("flt/joint_setpoint")


def test_filter_answers_a_repeated_sample_from_its_cache_without_stepping(bench: Bench) -> None:
    _filter_sample(
        bench, 4, 50.0
    )  # a force error: the target moves, so a second step would change the output
    assert bench.wait_for_stamp("flt/joint_setpoint", 4 * T_NS)
    _filter_sample(bench, 4, 50.0)
    assert wait_until(lambda: bench.stamps("flt/joint_setpoint").count(4 * T_NS) == 2, DEADLINE_S, bench.spin)
    first, again = (m for m in bench.received["flt/joint_setpoint"] if m.header.stamp.nanosec == 4 * T_NS)
    assert list(first.position) == list(again.position) and list(first.velocity) == list(again.velocity)
    _filter_sample(bench, 5, 50.0)
    assert bench.wait_for_stamp("flt/joint_setpoint", 5 * T_NS)
    assert list(bench.received["flt/joint_setpoint"][-1].position) != list(first.position)


def test_filter_refuses_a_non_positive_damping_ratio_and_keeps_running(bench: Bench) -> None:
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import GetParameters, SetParametersAtomically

    zeta = ParameterValue(type=ParameterType.PARAMETER_DOUBLE_ARRAY, double_array_value=[1.0, 1.0, 0.0])
    damping = ParameterValue(type=ParameterType.PARAMETER_STRING, string_value="zeta")
    request = SetParametersAtomically.Request(
        parameters=[Parameter(name="zeta", value=zeta), Parameter(name="damping", value=damping)]
    )
    result = bench.call(
        SetParametersAtomically, "/impedance_filter/set_parameters_atomically", request
    ).result
    # zeta = 0 is outside what a running filter may be retuned to (within 4x of its start value)
    assert not result.successful and "zeta[2] may be retuned at run time within 4x" in result.reason
    names = GetParameters.Request(names=["damping", "zeta"])
    values = bench.call(GetParameters, "/impedance_filter/get_parameters", names).values
    assert values[0].string_value == "C" and 0.0 not in list(values[1].double_array_value)
    _filter_sample(bench, 6, 0.0)
    assert bench.wait_for_stamp("flt/joint_setpoint", 6 * T_NS)


# -- estimators ---------------------------------------------------------------------------------------------
def test_indirect_adaptive_publishes_reference_and_estimate_per_sample(bench: Bench) -> None:
    q = [0.0, 0.2233, 1.2478]  # the benchmark's start, touching the plate at x_e = 0.13 m
    p = tool(q)
    for k, f in ((1, 0.0), (2, 10.0)):
        bench.publish("ind/task_reference", reference(k, p, 1000.0))
        bench.publish("ind/wrench", wrench(k, f))
        bench.publish("ind/joint_states", joint_state(k, q))
        assert bench.wait_for_stamp("ind/position_reference", k * T_NS)
        assert bench.wait_for_stamp("ind/environment_estimate", k * T_NS)
    estimate = bench.received["ind/environment_estimate"][-1]
    assert estimate.valid and estimate.estimator == "indirect_adaptive"
    assert 1_000.0 <= estimate.stiffness <= 1.0e6 and -0.5 <= estimate.location <= 0.5  # inside the bounds
    ref = bench.received["ind/position_reference"][-1]
    # (5.23): x_r = x̂_e + f_r / k̂_e along x = −z, with the estimates of the same sample
    assert -ref.position.z == pytest.approx(estimate.location + 1000.0 / estimate.stiffness, rel=1e-12)
    assert -ref.force.z == 1000.0


def test_offline_identification_accepts_a_request_and_refuses_a_bad_one(bench: Bench) -> None:
    from hydro_msgs.srv import IdentifyEnvironment

    bad = bench.call(
        IdentifyEnvironment, "/identify_environment",
        IdentifyEnvironment.Request(initial_location=0.15, force_setpoint=-5.0),
    )  # fmt: skip
    assert not bad.success and "identification_force must be > 0" in bad.message
    good = bench.call(
        IdentifyEnvironment, "/identify_environment",
        IdentifyEnvironment.Request(initial_location=0.15, force_setpoint=1000.0),
    )  # fmt: skip
    assert good.success and math.isnan(good.stiffness)  # accepted; no earlier identification to report


# -- task ---------------------------------------------------------------------------------------------------
def test_task_in_joint_mode_drives_joint_2_through_the_benchmark_from_the_start_posture(bench: Bench) -> None:
    from hydro.base.clock import CONTROL_PERIOD
    from hydro.control.setpoints import benchmark

    bench_2 = benchmark("large_step_ramp", CONTROL_PERIOD)
    k = int(np.argmax(bench_2.q_d != 0.0)) + 5  # a sample where the set-point has left the start
    for stamp in (0, k):
        bench.publish("tsk/joint_states", joint_state(stamp, Q if stamp == 0 else [0.3, -0.2, 1.0]))
        assert bench.wait_for_stamp("tsk/joint_setpoint", stamp * T_NS)
    sp = bench.received["tsk/joint_setpoint"][-1]
    # the start posture (the first sample), joint 2 offset by the benchmark's sample k (t_k = k·T)
    assert list(sp.position) == [Q[0], Q[1] + bench_2.q_d[k], Q[2]]
    assert sp.velocity[1] == bench_2.qd_d[k] and sp.velocity[0] == sp.velocity[2] == 0.0
