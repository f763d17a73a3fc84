"""Driver conformance: the topic contract any Unimate driver must keep (docs/driver.md, "the topic contract"),
checked on real processes — only what the contract says (no rule of the simulator's: exact k·T stamps only
in lockstep, quantisation on the driver's declared ``encoder_resolution``, the reset's ``success``, not its
text).

Runs against ``hydro_sim driver`` by default; ``hydro conformance --driver "COMMAND LINE"`` runs it against
any command (``HYDRO_DRIVER_COMMAND``; or ``HYDRO_DRIVER=package/executable``); ``HYDRO_DRIVER_LOCKSTEP=0``
skips the simulated-time tests a hardware driver cannot offer. Each check records its measured figure
(``record_property``), which ``hydro conformance --json`` reports.
"""

from __future__ import annotations

import math
import os
import shlex
import signal
import subprocess
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import call_service, release
from driver_probe import DriverProbe, stamp_ns

from hydro import topics
from hydro.graph.processes import Graph, NodeSpec

pytestmark = pytest.mark.ros

DRIVER = os.environ.get("HYDRO_DRIVER", "hydro_sim/driver")
#: a command line that starts the driver under test (``hydro conformance --driver``); wins over DRIVER
COMMAND = os.environ.get("HYDRO_DRIVER_COMMAND", "")
LOCKSTEP = os.environ.get("HYDRO_DRIVER_LOCKSTEP", "1") != "0"
T = 0.002  # control period the driver is started with [s]
WATCHDOG = 0.05  # [s]
STARTUP_TIMEOUT = 90.0  # wall seconds: the numba kernels may compile on a cold cache
U_MAX = 3.0  # V, thesis ch. 3.1: no driver may apply more

#: The driver's safety limits: read-only parameters, bounded at start, never changed while it runs
#: (docs/driver.md: the topic contract).
LIMIT_PARAMETERS = ("u_max", "watchdog_timeout", "force_limit", "command_max_age", "estop_heartbeat")
#: The contract's read-only driver parameters the checks use (docs/driver.md: the topic contract).
DECLARED = ("encoder_resolution", "control_period", *LIMIT_PARAMETERS)
#: How much older than ``command_max_age`` the sample an old command answers is (its age on the driver's
#: clock is at least this × the limit: the probe heard the sample after the driver published it).
OLD_FACTOR = 1.5
#: How far ahead of the newest sample heard a command for a sample not yet published is stamped [s]: more
#: than the probe can lag behind the driver on a loaded machine; a driver that wrongly accepts it refuses
#: the next commands as reordered for only this long.
AHEAD_S = 2.0
#: How far the median sample interval may lie from the declared control period (timer jitter is the
#: driver's; its rate is the contract's).
RATE_TOLERANCE = 0.05


class CommandDriver:
    """The driver under test started from a command line, in a session of its own (stopped as a group)."""

    def __init__(self, command: str, log_dir: Path) -> None:
        self.argv = shlex.split(command)
        self.log = log_dir / "driver_under_test.log"
        self.proc: subprocess.Popen[bytes] | None = None

    def __enter__(self) -> CommandDriver:
        with open(self.log, "wb") as out:
            self.proc = subprocess.Popen(
                self.argv, stdout=out, stderr=subprocess.STDOUT, start_new_session=True
            )
        return self

    def __exit__(self, *_exc: object) -> None:
        assert self.proc is not None
        for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
            if self.proc.poll() is not None:
                break
            os.killpg(self.proc.pid, sig)
            try:
                self.proc.wait(15.0)
            except subprocess.TimeoutExpired:
                continue

    def failed(self) -> dict[str, int]:
        code = None if self.proc is None else self.proc.poll()
        return {} if code is None else {"driver_under_test": code}

    def log_text(self, _name: str) -> str:
        return self.log.read_text(errors="replace") if self.log.exists() else ""


def _driver(
    mode: str,
    log_dir: Path,
    sim: dict[str, object] | None = None,
    contract: dict[str, float] | None = None,
) -> Graph | CommandDriver:
    """The driver under test: ``COMMAND`` as given, else ``DRIVER`` (hydro_sim with ``sim`` parameters).

    ``contract``: contract parameters the check needs set, given to either (a command line gets them as
    ROS arguments after its own: ``--ros-args -p name:=value``).
    """
    if COMMAND:
        extra = "".join(f" -p {k}:={v!r}" for k, v in (contract or {}).items())
        return CommandDriver(COMMAND + (f" --ros-args{extra}" if extra else ""), log_dir)
    package, executable = DRIVER.split("/")
    # command_max_age at its maximum: the test process answers samples late on a loaded machine (the age
    # rule has tests of its own, tests/ros/test_faults.py)
    params: dict[str, object] = (
        {"mode": mode, "control_period": T, "watchdog_timeout": WATCHDOG, "command_max_age": 1.0}
        if DRIVER == "hydro_sim/driver"
        else {}
    )
    if DRIVER == "hydro_sim/driver":
        params.update(sim or {})
    params.update(contract or {})
    return Graph([NodeSpec(package, executable, "driver_under_test", params)], log_dir)


def driver_node(probe: DriverProbe) -> tuple[str, str]:
    """(namespace, name) of the node publishing joint_states (the driver under test). Waited for: discovery
    tells a publisher's node name after the publisher itself ("_UNKNOWN_" once in CI under load)."""

    def named() -> list[Any]:
        return [
            i
            for i in probe.node.get_publishers_info_by_topic(topics.JOINT_STATES)
            if "_UNKNOWN_" not in i.node_name
        ]

    probe.wait_for(lambda: bool(named()), DEADLINE_S, "a named publisher of joint_states")
    infos = named()
    return infos[0].node_namespace, infos[0].node_name


def declared(probe: DriverProbe) -> dict[str, object]:
    """The driver's declared contract parameters (:data:`DECLARED`) that it has, by name."""
    from rcl_interfaces.msg import ParameterType
    from rcl_interfaces.srv import GetParameters

    namespace, name = driver_node(probe)
    service = f"{namespace.rstrip('/')}/{name}/get_parameters"
    result = call_service(probe.node, GetParameters, service, GetParameters.Request(names=list(DECLARED)))
    answers = list(zip(DECLARED, result.values, strict=False))
    if len(result.values) != len(DECLARED):
        # rclpy answers nothing at all when one asked name is undeclared: one at a time, so a missing
        # parameter fails only the checks that need it, naming it (_declared)
        answers = []
        for key in DECLARED:
            one = call_service(probe.node, GetParameters, service, GetParameters.Request(names=[key]))
            answers += [(key, v) for v in one.values[:1]]
    values: dict[str, object] = {}
    for key, value in answers:
        if value.type == ParameterType.PARAMETER_DOUBLE:
            values[key] = value.double_value
        elif value.type == ParameterType.PARAMETER_DOUBLE_ARRAY:
            values[key] = list(value.double_array_value)
    return values


@pytest.fixture(scope="module")
def realtime(rclpy_session: None, tmp_path_factory: pytest.TempPathFactory) -> Iterator[DriverProbe]:
    from rclpy.node import Node

    with _driver("realtime", tmp_path_factory.mktemp("realtime")) as graph:
        node = Node("conformance_realtime")
        probe = DriverProbe(node, graph)
        try:
            probe.wait_for(lambda: len(probe.joint) > 5, STARTUP_TIMEOUT, "joint_states from the driver")
            probe.wait_inputs_matched(STARTUP_TIMEOUT)
            probe.declared = declared(probe)
            yield probe
        finally:
            release(node)
            assert not graph.failed(), probe.exited()


def _declared(probe: DriverProbe, name: str) -> object:
    value = probe.declared.get(name)
    assert value is not None, (
        f"parameter {name}: the driver declares none (rule: the contract's read-only parameters "
        f"{', '.join(DECLARED)}, docs/driver.md)"
    )
    return value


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
    now = _latest_applied(probe).tolist() if probe.actuator else None
    if applied is None or now == applied:
        raise AssertionError(f"{what}: applied {now} as commanded, but it did not hold within {DEADLINE_S} s")
    raise AssertionError(f"{what}: applied {now}, not {applied}")


def _applied_while_commanding(
    probe: DriverProbe, send: Callable[[], None], after_ns: int = -1
) -> list[list[float]]:
    """``send()`` every 5 ms until the driver has published :data:`WATCHED_SAMPLES` samples newer than the
    newest heard and than ``after_ns`` (a state's stamp: on a loaded machine its samples can be heard
    after the state); the voltages it applied in them."""
    newest = max(stamp_ns(probe.actuator[-1]), after_ns)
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


def test_driver_offers_every_topic_of_the_contract_with_its_type(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    node = realtime.node
    name = driver_node(realtime)[1]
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
            seen[topic] = [i.topic_type for i in infos if i.node_name == name]
        for topic in expected_sub:
            infos = node.get_subscriptions_info_by_topic(topic)
            # the types, once each (hydro_sim reads the e-stop twice: reliable and best effort)
            seen[topic] = sorted({i.topic_type for i in infos if i.node_name == name})
        seen[topics.ESTOP_RESET] = dict(node.get_service_names_and_types()).get("/" + topics.ESTOP_RESET, [])
        return seen

    expected = {t: [m] for t, m in {**expected_pub, **expected_sub}.items()}
    expected[topics.ESTOP_RESET] = ["std_srvs/srv/Trigger"]
    # graph information propagates by discovery: wait for it, then compare exactly
    try:
        realtime.wait_for(lambda: offered() == expected, 10.0, "the driver's endpoints")
    except AssertionError:
        assert offered() == expected
    record_property("driver_node", name)


def test_driver_outputs_are_reliable_so_the_controllers_match_them(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """The controllers read the driver's outputs reliable (any durability, any depth): a best-effort writer
    would not match them. The QoS each output is offered with is the figure."""
    from rclpy.qos import ReliabilityPolicy

    name = driver_node(realtime)[1]
    offered = {}
    for topic in (topics.JOINT_STATES, topics.WRENCH, topics.ACTUATOR_STATES, topics.DIAGNOSTICS,
                  topics.SAFETY_STATE):  # fmt: skip
        for info in realtime.node.get_publishers_info_by_topic(topic):
            if info.node_name == name:
                q = info.qos_profile
                offered[topic] = f"{q.reliability.name.lower()}, {q.durability.name.lower()}"
                assert q.reliability == ReliabilityPolicy.RELIABLE, (topic, offered[topic])
    record_property("offered_qos", offered)


def test_joint_states_are_quantised_on_the_declared_encoder_resolution(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    resolution = np.asarray(_declared(realtime, "encoder_resolution"), dtype=float)
    assert resolution.shape == (3,) and np.all(resolution > 0), resolution
    realtime.spin(0.3)
    recent = realtime.joint[-50:]
    worst = 0.0
    for msg in recent:
        assert sorted(msg.name) == sorted(topics.JOINT_NAMES), msg.name
        order = [list(msg.name).index(n) for n in topics.JOINT_NAMES]
        counts = np.array(msg.position)[order] / resolution
        # an integer number of encoder counts, up to float64 rounding of count × resolution
        worst = max(worst, float(np.max(np.abs(counts - np.round(counts)))))
        assert len(msg.velocity) == 3 and len(msg.effort) == 3
        assert all(math.isfinite(v) for v in (*msg.position, *msg.velocity, *msg.effort))
    record_property("resolution", resolution.tolist())
    record_property("worst_off_count", worst)
    assert worst <= 1e-6, f"positions {worst} counts off the declared resolution {resolution.tolist()}"


def test_samples_come_once_per_declared_control_period(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """Realtime: stamps strictly increasing, the median interval the declared period (the driver's clock;
    not an exact k·T grid: that is lockstep's rule, test_driver_lockstep.py)."""
    from rclpy.qos import QoSProfile
    from sensor_msgs.msg import JointState

    period = float(_declared(realtime, "control_period"))  # type: ignore[arg-type]
    # consecutive samples: a reader of its own with a deep cache (the probe's keeps 50, and the probe is
    # spun between checks only: it drops samples meanwhile)
    heard: list[int] = []
    reader = realtime.node.create_subscription(
        JointState, topics.JOINT_STATES, lambda m: heard.append(stamp_ns(m)), QoSProfile(depth=5000)
    )
    try:
        realtime.wait_for(lambda: len(heard) >= 200, DEADLINE_S, "200 consecutive samples")
    finally:
        realtime.node.destroy_subscription(reader)
    stamps = np.array(heard[-150:])
    steps = np.diff(stamps) * 1e-9
    assert np.all(steps > 0), "joint_states stamps must strictly increase"
    median = float(np.median(steps))
    record_property("median_period_s", median)
    record_property("p99_period_s", float(np.percentile(steps, 99)))
    assert abs(median - period) <= RATE_TOLERANCE * period, (
        f"joint_states: median sample interval {median * 1e3:.3f} ms against the declared control_period "
        f"{period * 1e3:g} ms (rule: within {RATE_TOLERANCE:.0%}); run the driver's loop at a real-time "
        "priority (chrt -f 20) and at a period the machine holds (docs/driver.md, \"Rate and priority\")"
    )


def test_wrench_force_z_is_compression_in_a_named_sensor_frame(realtime: DriverProbe) -> None:
    """The contact force is ``force.z`` (compression, N, >= 0); the other five fields are whatever the
    sensor says (a 6-axis sensor behind ros2_control's force_torque_sensor_broadcaster never says 0), but
    finite: the controllers drop a sample with a non-finite field."""
    realtime.spin(0.2)
    for msg in realtime.wrench[-20:]:
        w = msg.wrench
        assert msg.header.frame_id, "wrench: header.frame_id must name the sensor frame"
        others = (w.force.x, w.force.y, w.torque.x, w.torque.y, w.torque.z)
        assert all(math.isfinite(v) for v in others), f"wrench: force.x/y, torque must be finite: {others}"
        assert w.force.z >= 0.0 and math.isfinite(w.force.z), (
            f"wrench: force.z is the contact force in compression, finite and >= 0, got {w.force.z}"
        )


def test_actuator_states_are_complete_and_physical(realtime: DriverProbe) -> None:
    realtime.spin(0.2)
    for msg in realtime.actuator[-20:]:
        assert sorted(msg.name) == sorted(topics.JOINT_NAMES)
        # absolute pressures in Pa: finite, not negative (a driver without pressure sensors sends 0)
        for p in (*msg.chamber_a_pressure, *msg.chamber_b_pressure, msg.supply_pressure):
            assert math.isfinite(p) and p >= 0.0, p
        assert len(msg.chamber_a_pressure) == 3 and len(msg.chamber_b_pressure) == 3
        assert len(msg.spool_position) == 3 and len(msg.applied_voltage) == 3


def test_every_diagnostics_status_carries_a_hardware_id(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    needed = ("watchdog", "safety", "commands", "e-stop", "saturation", "force sensor")
    realtime.wait_for(
        lambda: all(realtime.status(f": {n}") is not None for n in needed), DEADLINE_S, "every status"
    )
    # the contract's statuses ('…: watchdog', …; the prefix is the driver's), as the driver sends them
    statuses = [
        s for a in realtime.diagnostics[-20:] for s in a.status if s.name.rpartition(": ")[2] in needed
    ]
    record_property("hardware_ids", sorted({s.hardware_id for s in statuses}))
    assert all(s.hardware_id for s in statuses), [s.name for s in statuses if not s.hardware_id]


def test_safety_state_says_whether_the_valves_apply_commands(realtime: DriverProbe) -> None:
    """``valves_closed`` is false while the driver applies commands and true once its watchdog has closed
    them; the first check that commands, so the first command after the driver's start is the one whose
    state is checked. The controllers hold while the valves are closed without a stop (no command applied
    yet, hydro.safety.hold.Freeze.holds_at): a driver that applied commands but still said closed (the
    reference driver did, until it published the change of its first command) would leave them held, the NPI
    answering with trial steps towards the held set-point."""
    held = [0.0, 0.4, 0.0]
    _command_until(
        realtime, held, held, "safety_state valves open while commands apply",
        until=lambda: bool(realtime.safety) and not realtime.safety[-1].valves_closed,
    )  # fmt: skip
    realtime.wait_for(
        lambda: not _latest_applied(realtime).any() and realtime.safety[-1].valves_closed,
        DEADLINE_S,
        "safety_state valves closed after the watchdog closed them",
    )


def test_watchdog_closes_the_valves_when_commands_stop(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    timeout = float(_declared(realtime, "watchdog_timeout"))  # type: ignore[arg-type]
    _command_until(realtime, [0.0, 0.5, 0.0], [0.0, 0.5, 0.0], "a fresh command")
    last_open = stamp_ns(realtime.actuator[-1])
    realtime.wait_for(
        lambda: not _latest_applied(realtime).any(), DEADLINE_S, "valves closed after commands stopped"
    )
    # on the driver's own clock, from the newest sample at the last command to the first with 0 V: the
    # watchdog time plus the command's way to the driver (recorded, not bounded: the way is the machine's)
    closed = [
        stamp_ns(m) for m in realtime.actuator if not any(m.applied_voltage) and stamp_ns(m) > last_open
    ]
    if closed:
        record_property("closed_after_s", (min(closed) - last_open) * 1e-9)
    record_property("watchdog_timeout_s", timeout)
    realtime.wait_for(
        lambda: (s := realtime.status("watchdog")) is not None and s.level != b"\x00",
        DEADLINE_S,
        "a watchdog diagnostic",
    )


def test_commands_are_saturated_at_u_max_and_reported(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    u_max = float(realtime.declared.get("u_max", U_MAX))  # type: ignore[arg-type]
    assert 0.0 < u_max <= U_MAX, u_max
    _command_until(realtime, [5.0, -7.0, 0.25], [u_max, -u_max, 0.25], "the saturated command")
    record_property("applied_v", [u_max, -u_max, 0.25])
    _command_until(  # still commanding: the diagnostic reports the state of its time (10 Hz)
        realtime, [5.0, -7.0, 0.25], [u_max, -u_max, 0.25], "saturation diagnostic",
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
    # latched, not a watchdog trip of a slow probe's commands (0 V too, but the next command reopens it)
    _command_until(
        realtime, held, [0.0, 0.0, 0.0], "e-stop must close the valves whatever is commanded",
        until=lambda: bool(realtime.safety) and realtime.safety[-1].latched,
    )  # fmt: skip
    latched_at = stamp_ns(realtime.safety[-1])  # the first sample whose period has the stop
    closed = _applied_while_commanding(realtime, lambda: realtime.command(held), latched_at)
    assert not np.any(closed), f"applied after the e-stop latched at {latched_at / 1e9:.3f} s: {closed}"
    # the controllers are told to hold, with the cause and the limits in force
    realtime.wait_for(
        lambda: bool(realtime.safety) and realtime.safety[-1].hold, DEADLINE_S, "safety_state hold"
    )
    state = realtime.safety[-1]
    assert state.latched and state.valves_closed and state.estop_asserted and state.cause == state.CAUSE_ESTOP
    assert state.watchdog_timeout == realtime.declared.get("watchdog_timeout", state.watchdog_timeout)
    assert 0.0 < state.voltage_limit <= U_MAX
    # a reset while the e-stop input is still asserted is refused (the reply's text is the driver's);
    # the valves stay closed
    realtime.reset_estop(expect_success=False)
    assert not np.any(_applied_while_commanding(realtime, lambda: realtime.command(held)))
    realtime.estop_pub.publish(Bool(data=False))  # releasing the button does not un-latch
    closed = _applied_while_commanding(realtime, lambda: realtime.command(held))
    assert not np.any(closed)
    _command_until(
        realtime, held, [0.0, 0.0, 0.0], "a latched-stop ERROR",
        until=lambda: (s := realtime.status("safety")) is not None and s.level == b"\x02",
    )  # fmt: skip
    realtime.reset_estop()
    # still commanding while waiting for the state: without fresh commands the watchdog closes the valves
    # again within its timeout, and a state "running" followed by "watchdog" before the probe looked was
    # missed (CI, load 13: "timed out waiting for safety_state running again")
    _command_until(
        realtime, held, held, "commands applied again and safety_state running after the reset",
        until=lambda: bool(realtime.safety)
        and not realtime.safety[-1].hold
        and not realtime.safety[-1].valves_closed,
    )  # fmt: skip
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
        _command_until(
            realtime, held, [0.0, 0.0, 0.0], "a best-effort e-stop must close the valves",
            until=lambda: bool(realtime.safety) and realtime.safety[-1].latched,
        )  # fmt: skip
        button.publish(Bool(data=False))
        realtime.wait_for(
            lambda: bool(realtime.safety) and not realtime.safety[-1].estop_asserted, DEADLINE_S, "release"
        )
        realtime.reset_estop()
        _command_until(realtime, held, held, "commands applied again after the reset")
        _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")
    finally:
        realtime.node.destroy_publisher(button)


def _command_value(probe: DriverProbe, part: str, key: str) -> int:
    """An integer value of the driver's '…: commands'-like status ``part`` (-1 while it has none)."""
    status = probe.status(part)
    values = {} if status is None else {kv.key: kv.value for kv in status.values}
    return int(values.get(key, -1))


def test_commands_from_a_second_publisher_are_refused_and_counted(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """One commander (README: the topic contract, ``valve_command``): the publisher whose commands the
    driver applies holds the claim while it keeps commanding; a second node's commands — correctly stamped,
    twice as often — are never applied, and the driver counts them (``refused_foreign`` on its
    ``…: commands`` status). Once the commander has been silent for the watchdog time the claim lapses: the
    second node may take over (a restarted controller does). Issue 23: such a node at ~400 Hz had its
    commands applied in 92-98 % of the samples."""
    from driver_probe import QOS
    from hydro_msgs.msg import ValveCommand
    from rclpy.node import Node

    held, foreign = [0.0, 0.4, 0.0], [0.0, 1.5, 0.0]
    rogue = Node("conformance_rogue_commander", context=realtime.node.context)
    rogue_pub = rogue.create_publisher(ValveCommand, topics.VALVE_COMMAND, QOS)
    sent = 0

    def rogue_command() -> None:
        nonlocal sent
        msg = ValveCommand()
        newest = stamp_ns(realtime.joint[-1]) if realtime.joint else 0
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(newest, 1_000_000_000)
        msg.name, msg.voltage = list(topics.JOINT_NAMES), foreign
        rogue_pub.publish(msg)
        sent += 1

    try:
        realtime.wait_for(lambda: rogue_pub.get_subscription_count() >= 1, DEADLINE_S, "the rogue matched")
        _command_until(realtime, held, held, "the commander's command")
        before = _command_value(realtime, ": commands", "refused_foreign")

        def both() -> None:  # the rogue twice per commander command, right after it: its would be newest
            realtime.command(held)
            rogue_command()
            rogue_command()

        applied = [a for _ in range(4) for a in _applied_while_commanding(realtime, both)]
        assert foreign not in applied, f"a second publisher's command was applied in {applied.count(foreign)}"
        assert all(a in (held, [0.0, 0.0, 0.0]) for a in applied), applied
        realtime.wait_for(
            lambda: _command_value(realtime, ": commands", "refused_foreign") > max(before, 0),
            DEADLINE_S, "refused_foreign counting the second publisher's commands",
        )  # fmt: skip
        refused = _command_value(realtime, ": commands", "refused_foreign")
        record_property("foreign_sent", sent)
        record_property("foreign_applied_samples", applied.count(foreign))
        record_property("refused_foreign", refused)
        status = realtime.status(": commands")
        assert status is not None and status.level != b"\x00", "refused foreign commands must WARN"
        # the commander goes silent: after the watchdog time the claim lapses and the other may command
        _command_until(
            realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "the commander's last command"
        )
        deadline = time.monotonic() + DEADLINE_S
        while time.monotonic() < deadline and _latest_applied(realtime).tolist() != foreign:
            rogue_command()
            realtime.spin(0.005)
        assert _latest_applied(realtime).tolist() == foreign, "the claim did not lapse after the silence"
        values = {kv.key: kv.value for kv in status.values}
        record_property("foreign_publishers", values.get("foreign_publishers", ""))
        if not COMMAND and DRIVER == "hydro_sim/driver":  # hydro_sim names them (the contract does not ask)
            assert rogue.get_name() in values.get("foreign_publishers", ""), values
    finally:
        rogue.destroy_publisher(rogue_pub)
        rogue.destroy_node()
    # the rogue gone and silent: the probe takes the claim back (the next checks command through it)
    _command_until(realtime, held, held, "the probe's commands applied again after the rogue left")
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")


def test_a_command_older_than_the_newest_accepted_is_refused_and_counted(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """A command that overtook an older one on the way: the older, arriving after it, is refused and
    counted (``refused_reordered``), never applied (issue 23: 290 of 290 such samples were applied)."""
    held, older = [0.0, 0.4, 0.0], [0.0, -0.6, 0.0]
    _command_until(realtime, held, held, "the newer command")
    before = _command_value(realtime, ": commands", "refused_reordered")

    def reordered() -> None:  # the answer to the newest sample, then an answer to the one before it
        if len(realtime.joint) < 2:
            return
        realtime.command(held, stamp_ns(realtime.joint[-1]))
        realtime.command(older, stamp_ns(realtime.joint[-2]))

    applied = [a for _ in range(2) for a in _applied_while_commanding(realtime, reordered)]
    assert older not in applied, f"an older command applied after a newer one: {applied.count(older)} samples"
    realtime.wait_for(
        lambda: _command_value(realtime, ": commands", "refused_reordered") > max(before, 0),
        DEADLINE_S, "refused_reordered counting the older commands",
    )  # fmt: skip
    record_property("refused_reordered", _command_value(realtime, ": commands", "refused_reordered"))
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")


def test_a_command_without_joint_names_is_dropped(realtime: DriverProbe) -> None:
    """``name`` says which valve each voltage is for; an empty list could drive the wrong joint."""
    good, unnamed = [0.0, 0.3, 0.0], [0.0, 0.7, 0.0]
    _command_until(realtime, good, good, "the good command")
    for applied in _applied_while_commanding(realtime, lambda: realtime.command(unnamed, names=[])):
        assert applied in (good, [0.0, 0.0, 0.0]), applied
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")


def test_an_estop_is_cleared_only_by_its_own_publisher(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """The e-stop per publisher: a second node's ``false`` does not release the button's ``true`` and its
    ``estop_reset`` is refused while the button asserts; the button's node gone while asserting leaves the
    stop latched until a reset, which it no longer blocks. Issue 23: a second node's false and reset
    cleared the stop, valves open in 402 of 466 samples while the button was still pressed."""
    from driver_probe import QOS
    from rclpy.node import Node
    from std_msgs.msg import Bool
    from std_srvs.srv import Trigger

    context = realtime.node.context
    button_node = Node("conformance_estop_button", context=context)
    other_node = Node("conformance_estop_other", context=context)
    button = button_node.create_publisher(Bool, topics.ESTOP, QOS)
    other = other_node.create_publisher(Bool, topics.ESTOP, QOS)
    held = [0.0, 0.4, 0.0]

    def reset() -> Any:
        return call_service(realtime.node, Trigger, topics.ESTOP_RESET, Trigger.Request())

    try:
        for pub in (button, other):
            realtime.wait_for(lambda p=pub: p.get_subscription_count() >= 1, DEADLINE_S, "an e-stop match")
        _command_until(realtime, held, held, "the command before the e-stop")
        button.publish(Bool(data=True))
        _command_until(
            realtime, held, [0.0, 0.0, 0.0], "the button's e-stop closes the valves",
            until=lambda: bool(realtime.safety) and realtime.safety[-1].latched,
        )  # fmt: skip

        def released_by_the_other() -> None:
            other.publish(Bool(data=False))
            realtime.command(held)

        closed = _applied_while_commanding(realtime, released_by_the_other)
        assert not np.any(closed), "another publisher's false opened the valves"
        assert realtime.safety[-1].estop_asserted, "another publisher's false released the button's true"
        refused = reset()
        assert not refused.success, f"the reset was accepted while the button asserts: {refused.message}"
        record_property("reset_refused", refused.message)
        if not COMMAND and DRIVER == "hydro_sim/driver":  # hydro_sim names the source
            assert button_node.get_name() in refused.message, refused.message
        assert not np.any(_applied_while_commanding(realtime, released_by_the_other))
        # the button's node leaves the graph while asserting: latched until a reset, which it no longer blocks
        button_node.destroy_publisher(button)
        button_node.destroy_node()
        button_node = None
        assert not np.any(_applied_while_commanding(realtime, lambda: realtime.command(held)))
        deadline = time.monotonic() + DEADLINE_S
        while not (answer := reset()).success and time.monotonic() < deadline:
            realtime.command(held)
            realtime.spin(0.05)
        assert answer.success, f"the reset stayed refused after the asserting node left: {answer.message}"
        _command_until(realtime, held, held, "commands applied again after the reset")
        _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")
    finally:
        other_node.destroy_publisher(other)
        other_node.destroy_node()
        if button_node is not None:
            button_node.destroy_publisher(button)
            button_node.destroy_node()


def _counted(probe: DriverProbe, part: str, key: str, before: int, what: str, more: int = 1) -> int:
    """Wait until the integer ``key`` of the driver's ``…{part}`` status is ``more`` above ``before``;
    return it. A failure names the status, the key and what it should have counted."""
    need = max(before, 0) + more
    try:
        probe.wait_for(lambda: _command_value(probe, part, key) >= need, DEADLINE_S, what)
    except AssertionError as error:
        status = probe.status(part)
        has = "no such status" if status is None else {kv.key: kv.value for kv in status.values}
        raise AssertionError(
            f"diagnostics '…{part}': {key} did not count {what} (rule: docs/driver.md, the topic contract; "
            f"it was {before}, needs {need}, now {has}; {error})"
        ) from None
    return _command_value(probe, part, key)


def _closed_after_commands_stop(probe: DriverProbe) -> int:
    """Stop commanding, wait for the watchdog to close the valves; return the newest sample's stamp then
    (newer than every command accepted so far)."""
    probe.wait_for(
        lambda: not _latest_applied(probe).any(), DEADLINE_S, "valves closed after commands stopped"
    )
    newest = stamp_ns(probe.joint[-1])
    probe.wait_for(lambda: stamp_ns(probe.joint[-1]) > newest, DEADLINE_S, "a sample after the last command")
    return stamp_ns(probe.joint[-1])


def test_a_command_answering_a_sample_older_than_command_max_age_is_refused_and_counted(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """Realtime: a command answering a sample the driver published more than ``command_max_age`` ago was
    computed from a state the arm has left: refused, never applied, counted as ``refused_old`` on the
    ``…: commands`` status. The sample is newer than every command accepted so far, so the refusal is the
    age rule's, not the reordering rule's."""
    max_age = float(_declared(realtime, "command_max_age"))  # type: ignore[arg-type]
    stale = [0.0, -0.6, 0.0]
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "the valves at 0 V")
    sample = _closed_after_commands_stop(realtime)
    heard = time.monotonic()
    realtime.wait_for(
        lambda: time.monotonic() - heard > OLD_FACTOR * max_age, DEADLINE_S + OLD_FACTOR * max_age,
        f"{OLD_FACTOR} x command_max_age after the sample",
    )  # fmt: skip
    realtime.fresh_diagnostics(DEADLINE_S)
    before = _command_value(realtime, ": commands", "refused_old")
    applied = _applied_while_commanding(realtime, lambda: realtime.command(stale, sample))
    age = time.monotonic() - heard
    assert stale not in applied, (
        f"valve_command: a command answering a sample published over {age:.2f} s ago was applied in "
        f"{applied.count(stale)} of {len(applied)} samples (rule: refused when older than command_max_age "
        f"{max_age:g} s)"
    )
    refused = _counted(realtime, ": commands", "refused_old", before, "the commands answering an old sample")
    record_property("command_max_age_s", max_age)
    record_property("answered_sample_age_s", round(age, 3))
    record_property("refused_old", refused)


def test_a_command_for_a_sample_not_yet_published_is_refused_and_counted(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """Realtime: a command stamped ahead of the newest sample answers nothing the driver has published:
    refused, never applied, counted as ``refused_future`` on the ``…: commands`` status."""
    ahead = [0.0, 0.6, 0.0]
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "the valves at 0 V")
    _closed_after_commands_stop(realtime)
    realtime.fresh_diagnostics(DEADLINE_S)
    before = _command_value(realtime, ": commands", "refused_future")

    def send() -> None:
        realtime.command(ahead, stamp_ns(realtime.joint[-1]) + int(AHEAD_S * 1e9))

    applied = _applied_while_commanding(realtime, send)
    assert ahead not in applied, (
        f"valve_command: a command stamped {AHEAD_S:g} s ahead of the newest sample was applied in "
        f"{applied.count(ahead)} of {len(applied)} samples (rule: a sample not yet published is refused)"
    )
    refused = _counted(realtime, ": commands", "refused_future", before, "the commands stamped ahead")
    record_property("stamped_ahead_s", AHEAD_S)
    record_property("refused_future", refused)


def test_every_watchdog_trip_is_counted(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """``trips`` on the ``…: watchdog`` status counts each time the watchdog closed the valves: two trips
    more after commanding and falling silent twice."""
    held = [0.0, 0.4, 0.0]
    _command_until(realtime, held, held, "a fresh command")
    _closed_after_commands_stop(realtime)  # the trip of this silence, before the count is read
    realtime.fresh_diagnostics(DEADLINE_S)
    before = _command_value(realtime, ": watchdog", "trips")
    for trip in (1, 2):
        _command_until(realtime, held, held, f"a fresh command before trip {trip}")
        _closed_after_commands_stop(realtime)
    trips = _counted(realtime, ": watchdog", "trips", before, "two watchdog trips", more=2)
    record_property("trips", trips)


def test_every_latched_stop_is_counted(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """``stops`` counts the latched stops: on the ``…: safety`` status and in ``safety_state`` (one more
    for one e-stop), which also names the cause."""
    from std_msgs.msg import Bool

    held = [0.0, 0.4, 0.0]
    _command_until(
        realtime, held, held, "commands applied and safety_state running",
        until=lambda: bool(realtime.safety) and not realtime.safety[-1].latched,
    )  # fmt: skip
    realtime.fresh_diagnostics(DEADLINE_S)
    before, state_before = _command_value(realtime, ": safety", "stops"), realtime.safety[-1].stops
    realtime.estop_pub.publish(Bool(data=True))
    _command_until(
        realtime, held, [0.0, 0.0, 0.0], "the e-stop latched",
        until=lambda: bool(realtime.safety) and realtime.safety[-1].latched,
    )  # fmt: skip
    state = realtime.safety[-1]
    assert state.stops == state_before + 1, (
        f"safety_state: stops {state.stops} after one e-stop, was {state_before} (rule: counts latched stops)"
    )
    stops = _counted(realtime, ": safety", "stops", before, "the e-stop's latched stop")
    record_property("stops", stops)
    realtime.estop_pub.publish(Bool(data=False))
    realtime.wait_for(lambda: not realtime.safety[-1].estop_asserted, DEADLINE_S, "the e-stop released")
    realtime.reset_estop()
    _command_until(realtime, held, held, "commands applied again after the reset")
    _command_until(realtime, [0.0, 0.0, 0.0], [0.0, 0.0, 0.0], "valves closed again")


def test_safety_limits_are_read_only_while_the_driver_runs(
    realtime: DriverProbe, record_property: Callable[[str, object], None]
) -> None:
    """Each limit (:data:`LIMIT_PARAMETERS`) is fixed at start: ``set_parameters`` on it — even to the
    value in force, which any writable parameter accepts — is refused, and the value stays."""
    from rcl_interfaces.msg import Parameter, ParameterType, ParameterValue
    from rcl_interfaces.srv import SetParameters

    values = {key: float(_declared(realtime, key)) for key in LIMIT_PARAMETERS}  # type: ignore[arg-type]
    namespace, name = driver_node(realtime)
    service = f"{namespace.rstrip('/')}/{name}/set_parameters"
    accepted, reasons = [], {}
    for key, value in values.items():
        request = SetParameters.Request(parameters=[
            Parameter(name=key, value=ParameterValue(type=ParameterType.PARAMETER_DOUBLE, double_value=value))
        ])  # fmt: skip
        result = call_service(realtime.node, SetParameters, service, request).results[0]
        if result.successful:
            accepted.append(key)
        reasons[key] = result.reason
    record_property("refused_with", reasons)
    assert not accepted, (
        f"parameters {', '.join(accepted)}: set_parameters accepted at run time (rule: the safety limits are "
        "read-only, never changed while the driver runs: declare them read-only, docs/driver.md)"
    )
    after = declared(realtime)
    changed = {k: (v, after.get(k)) for k, v in values.items() if after.get(k) != v}
    assert not changed, f"safety limits changed by a refused set_parameters (before, after): {changed}"
