"""Driver conformance: the topic contract any Unimate driver must keep (README, "the topic contract"),
checked on real processes.

Runs against ``hydro_sim driver`` by default; point ``HYDRO_DRIVER=package/executable`` at a hardware driver
(``HYDRO_DRIVER_LOCKSTEP=0`` skips the simulated-time tests a hardware driver cannot offer).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np
import pytest
from driver_probe import DriverProbe, stamp_ns

from hydro import topics
from hydro.graph.processes import Graph, NodeSpec

pytestmark = pytest.mark.ros

DRIVER = os.environ.get("HYDRO_DRIVER", "hydro_sim/driver")
LOCKSTEP = os.environ.get("HYDRO_DRIVER_LOCKSTEP", "1") != "0"
T = 0.002  # control period the driver is started with [s]
WATCHDOG = 0.05  # [s]
STARTUP_TIMEOUT = 90.0  # wall seconds: the numba kernels may compile on a cold cache
U_MAX = 3.0  # V, thesis ch. 3.1
SUPPLY = 7.0e6  # Pa, thesis ch. 3.1 (7000 ± 500 kPa)


def _driver(mode: str, log_dir: Path) -> Graph:
    package, executable = DRIVER.split("/")
    # command_max_age at its maximum: the test process answers samples late on a loaded machine (the age
    # rule has tests of its own, tests/ros/test_faults.py)
    params = (
        {"mode": mode, "control_period": T, "watchdog_timeout": WATCHDOG, "command_max_age": 1.0}
        if DRIVER == "hydro_sim/driver"
        else {}
    )
    return Graph([NodeSpec(package, executable, "driver_under_test", params)], log_dir)


@pytest.fixture(scope="module")
def realtime(rclpy_session: None, tmp_path_factory: pytest.TempPathFactory) -> Iterator[DriverProbe]:
    from rclpy.node import Node

    with _driver("realtime", tmp_path_factory.mktemp("realtime")) as graph:
        node = Node("conformance_realtime")
        probe = DriverProbe(node)
        try:
            probe.wait_for(lambda: len(probe.joint) > 5, STARTUP_TIMEOUT, "joint_states from the driver")
            probe.wait_inputs_matched(STARTUP_TIMEOUT)
            yield probe
        finally:
            node.destroy_node()
            assert not graph.failed(), graph.log_text("driver_under_test")


def _latest_applied(probe: DriverProbe) -> np.ndarray:
    return np.array(probe.actuator[-1].applied_voltage)


#: Wall-clock deadline for the driver to show what a test waits for [s]: a deadline, not a measurement — a
#: loaded machine may take long; a driver that never does fails.
DEADLINE_S = 30.0
#: Driver samples a "nothing else happens" check watches (0.1 s at T = 2 ms): counted, not timed.
WATCHED_SAMPLES = 50


def _command_until(
    probe: DriverProbe,
    volts: list[float],
    applied: list[float] | None,
    what: str,
    until: Callable[[], bool] | None = None,
) -> None:
    """Send ``volts`` every 10 ms (fresher than the watchdog) until the driver reports ``applied`` and, if
    given, ``until()`` holds."""
    deadline = time.monotonic() + DEADLINE_S
    while time.monotonic() < deadline:
        probe.command(volts)
        probe.spin(0.01)
        if (
            probe.actuator
            and (applied is None or _latest_applied(probe).tolist() == applied)
            and (until is None or until())
        ):
            return
    raise AssertionError(f"{what}: applied {_latest_applied(probe).tolist()}, not {applied}")


def _applied_while_commanding(probe: DriverProbe, send: Callable[[], None]) -> list[list[float]]:
    """``send()`` every 5 ms until the driver has published :data:`WATCHED_SAMPLES` new samples; the
    voltages it applied in them."""
    newest = stamp_ns(probe.actuator[-1])
    seen: dict[int, list[float]] = {}
    deadline = time.monotonic() + DEADLINE_S
    while len(seen) < WATCHED_SAMPLES and time.monotonic() < deadline:
        send()
        probe.spin(0.005)
        for msg in probe.actuator[-20:]:
            if stamp_ns(msg) > newest:
                seen.setdefault(stamp_ns(msg), list(msg.applied_voltage))
    assert len(seen) >= WATCHED_SAMPLES, f"only {len(seen)} driver samples in {DEADLINE_S} s"
    return list(seen.values())


def test_driver_offers_every_topic_of_the_contract_with_its_type(realtime: DriverProbe) -> None:
    node = realtime.node
    expected_pub = {
        topics.JOINT_STATES: "sensor_msgs/msg/JointState",
        topics.WRENCH: "geometry_msgs/msg/WrenchStamped",
        topics.ACTUATOR_STATES: "hydro_msgs/msg/ActuatorState",
        topics.DIAGNOSTICS: "diagnostic_msgs/msg/DiagnosticArray",
        topics.SAFETY_STATE: "hydro_msgs/msg/SafetyState",
    }
    expected_sub = {topics.VALVE_COMMAND: "hydro_msgs/msg/ValveCommand", topics.ESTOP: "std_msgs/msg/Bool"}

    def offered() -> dict[str, list[str]]:
        seen = {}
        for topic in expected_pub:
            infos = node.get_publishers_info_by_topic(topic)
            seen[topic] = [i.topic_type for i in infos if i.node_name == "driver_under_test"]
        for topic in expected_sub:
            infos = node.get_subscriptions_info_by_topic(topic)
            # the types, once each (hydro_sim reads the e-stop twice: reliable and best effort)
            seen[topic] = sorted({i.topic_type for i in infos if i.node_name == "driver_under_test"})
        seen[topics.ESTOP_RESET] = dict(node.get_service_names_and_types()).get("/" + topics.ESTOP_RESET, [])
        return seen

    expected = {t: [m] for t, m in {**expected_pub, **expected_sub}.items()}
    expected[topics.ESTOP_RESET] = ["std_srvs/srv/Trigger"]
    # graph information propagates by discovery: wait for it, then compare exactly
    try:
        realtime.wait_for(lambda: offered() == expected, 10.0, "the driver's endpoints")
    except AssertionError:
        assert offered() == expected


def test_joint_states_are_encoder_quantised_and_stamped_once_per_control_period(
    realtime: DriverProbe,
) -> None:
    from hydro.plant import load_params

    resolution = load_params().encoder_resolution
    realtime.spin(0.3)
    recent = realtime.joint[-50:]
    for msg in recent:
        assert list(msg.name) == list(topics.JOINT_NAMES)
        counts = np.array(msg.position) / resolution
        # an integer number of encoder counts, up to float64 rounding of count × resolution
        assert np.allclose(counts, np.round(counts), rtol=0, atol=1e-6), counts
        assert len(msg.velocity) == 3 and len(msg.effort) == 3
    stamps = np.array([stamp_ns(m) for m in recent])
    steps = np.diff(stamps) / (T * 1e9)
    assert np.allclose(steps, np.round(steps), atol=1e-6) and np.all(steps >= 1), steps


def test_wrench_is_single_axis_compression_in_the_sensor_frame(realtime: DriverProbe) -> None:
    realtime.spin(0.2)
    for msg in realtime.wrench[-20:]:
        w = msg.wrench
        assert msg.header.frame_id, "the sensor frame must be named"
        assert (w.force.x, w.force.y, w.torque.x, w.torque.y, w.torque.z) == (0.0, 0.0, 0.0, 0.0, 0.0)
        assert w.force.z >= 0.0 and math.isfinite(w.force.z)


def test_actuator_pressures_are_physical_pascals(realtime: DriverProbe) -> None:
    realtime.spin(0.2)
    for msg in realtime.actuator[-20:]:
        assert list(msg.name) == list(topics.JOINT_NAMES)
        # between return (≈ 0) and supply (7 MPa ± 0.5 MPa ripple) in Pa, not kPa or bar
        for p in (*msg.chamber_a_pressure, *msg.chamber_b_pressure):
            assert 0.0 <= p <= SUPPLY + 0.5e6
        assert abs(msg.supply_pressure - SUPPLY) <= 0.5e6
        assert len(msg.spool_position) == 3 and len(msg.applied_voltage) == 3


def test_watchdog_closes_the_valves_when_commands_stop(realtime: DriverProbe) -> None:
    _command_until(realtime, [0.0, 0.5, 0.0], [0.0, 0.5, 0.0], "a fresh command")
    realtime.wait_for(
        lambda: not _latest_applied(realtime).any(), DEADLINE_S, "valves closed after commands stopped"
    )
    realtime.wait_for(
        lambda: (s := realtime.status("watchdog")) is not None and s.level != b"\x00",
        DEADLINE_S,
        "a watchdog diagnostic",
    )


def test_commands_are_saturated_at_three_volts_and_reported(realtime: DriverProbe) -> None:
    _command_until(realtime, [5.0, -7.0, 0.25], [U_MAX, -U_MAX, 0.25], "the saturated command")
    _command_until(  # still commanding: the diagnostic reports the state of its time (10 Hz)
        realtime, [5.0, -7.0, 0.25], [U_MAX, -U_MAX, 0.25], "saturation diagnostic",
        until=lambda: (s := realtime.status("saturation")) is not None and s.level != b"\x00",
    )  # fmt: skip
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")


def test_non_finite_or_wrong_sized_commands_are_dropped(realtime: DriverProbe) -> None:
    good = [0.0, 0.3, 0.0]
    for bad in ([math.nan, 1.0, 0.0], [0.0, math.inf, 0.0], [1.0, 2.0]):
        _command_until(realtime, good, good, "the good command")

        def send(bad: list[float] = bad) -> None:
            realtime.command(bad, names=["joint_1", "joint_2", "joint_3"][: len(bad)])

        # only bad commands now: the driver keeps the last good one until its watchdog closes the valves
        for applied in _applied_while_commanding(realtime, send):
            assert applied in (good, [0.0, 0.0, 0.0]), (bad, applied)
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")


def test_estop_latches_the_valves_closed_until_reset(realtime: DriverProbe) -> None:
    from std_msgs.msg import Bool

    held = [0.0, 0.4, 0.0]
    _command_until(realtime, held, held, "the command before the e-stop")
    realtime.estop_pub.publish(Bool(data=True))
    _command_until(realtime, held, [0.0, 0.0, 0.0], "e-stop must close the valves whatever is commanded")
    closed = _applied_while_commanding(realtime, lambda: realtime.command(held))
    assert not np.any(closed)
    # the controllers are told to hold, with the cause and the limits in force
    realtime.wait_for(
        lambda: bool(realtime.safety) and realtime.safety[-1].hold, DEADLINE_S, "safety_state hold"
    )
    state = realtime.safety[-1]
    assert state.latched and state.valves_closed and state.estop_asserted and state.cause == state.CAUSE_ESTOP
    assert state.watchdog_timeout == WATCHDOG and state.voltage_limit == U_MAX
    # a reset while the e-stop input is still asserted is refused, with the reason; the valves stay closed
    assert "still asserted" in realtime.reset_estop(expect_success=False)
    assert not np.any(_applied_while_commanding(realtime, lambda: realtime.command(held)))
    realtime.estop_pub.publish(Bool(data=False))  # releasing the button does not un-latch
    closed = _applied_while_commanding(realtime, lambda: realtime.command(held))
    assert not np.any(closed)
    _command_until(
        realtime, held, [0.0, 0.0, 0.0], "a latched-stop ERROR",
        until=lambda: (s := realtime.status("safety")) is not None and s.level == b"\x02",
    )  # fmt: skip
    assert "e-stop" in realtime.reset_estop()
    _command_until(realtime, held, held, "commands applied again after the reset")
    realtime.wait_for(
        lambda: not realtime.safety[-1].hold and not realtime.safety[-1].valves_closed,
        DEADLINE_S,
        "safety_state running again",
    )
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")


def test_a_best_effort_estop_publisher_reaches_the_driver(realtime: DriverProbe) -> None:
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Bool

    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    button = realtime.node.create_publisher(Bool, topics.ESTOP, best_effort)
    try:
        realtime.wait_for(lambda: button.get_subscription_count() >= 1, DEADLINE_S, "a match")
        held = [0.0, 0.4, 0.0]
        _command_until(realtime, held, held, "the command before the e-stop")
        button.publish(Bool(data=True))
        _command_until(realtime, held, [0.0, 0.0, 0.0], "a best-effort e-stop must close the valves")
        button.publish(Bool(data=False))
        realtime.wait_for(
            lambda: bool(realtime.safety) and not realtime.safety[-1].estop_asserted, DEADLINE_S, "release"
        )
        assert "e-stop" in realtime.reset_estop()
        _command_until(realtime, held, held, "commands applied again after the reset")
        _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")
    finally:
        realtime.node.destroy_publisher(button)
