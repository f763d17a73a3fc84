"""A test-side rclpy node that talks to a driver the way the controllers do (docs/driver.md's contract)."""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hydro_msgs.msg import ActuatorState, SafetyState, ValveCommand
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Bool
from std_srvs.srv import Trigger

from hydro import topics

QOS = QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE)
#: safety_state is read as the controllers read it: transient-local (a latched writer hands the probe the
#: state in force when it matches) and volatile (a default-QoS driver matches only that one)
SAFETY_QOS = (
    QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL),
    QoSProfile(depth=50, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE),
)


def stamp_ns(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


class DriverProbe:
    """Latest and recent messages of every driver output; publishers for its inputs."""

    def __init__(self, node: Node, driver: Any = None) -> None:
        self.node = node
        #: the driver under test (its ``failed()`` and ``log_text(name)``): a wait ends at once when it exits
        self.driver = driver
        self.joint: list[JointState] = []
        self.wrench: list[WrenchStamped] = []
        self.actuator: list[ActuatorState] = []
        self.diagnostics: list[DiagnosticArray] = []
        self.clock: list[Clock] = []
        self.safety: list[SafetyState] = []
        #: the driver's declared contract parameters (test_driver_conformance.declared)
        self.declared: dict[str, object] = {}
        #: diagnostics arrays heard so far (the store keeps only the newest)
        self.diagnostics_heard = 0
        for qos in SAFETY_QOS:  # a state heard twice, or an older one after a newer, is not kept again
            node.create_subscription(SafetyState, topics.SAFETY_STATE, self._on_safety, qos)
        for msg_type, topic, store in (
            (JointState, topics.JOINT_STATES, self.joint),
            (WrenchStamped, topics.WRENCH, self.wrench),
            (ActuatorState, topics.ACTUATOR_STATES, self.actuator),
            (Clock, topics.CLOCK, self.clock),
        ):
            node.create_subscription(msg_type, topic, lambda m, s=store: _keep(s, m), QOS)
        node.create_subscription(DiagnosticArray, topics.DIAGNOSTICS, self._on_diagnostics, QOS)
        self.command_pub = node.create_publisher(ValveCommand, topics.VALVE_COMMAND, QOS)
        self.estop_pub = node.create_publisher(Bool, topics.ESTOP, QOS)

    def _on_diagnostics(self, msg: DiagnosticArray) -> None:
        self.diagnostics_heard += 1
        _keep(self.diagnostics, msg)

    def fresh_diagnostics(self, timeout: float) -> None:
        """Take what the readers hold, then wait for two diagnostics arrays more: the newest status then
        reports the driver's state after this call (the contract says nothing of the arrays' stamps)."""
        self.spin(0.1)  # the messages queued while nobody spun the probe
        heard = self.diagnostics_heard
        self.wait_for(lambda: self.diagnostics_heard >= heard + 2, timeout, "the driver's next diagnostics")

    def _on_safety(self, msg: SafetyState) -> None:
        if self.safety and (stamp_ns(msg) < stamp_ns(self.safety[-1]) or msg == self.safety[-1]):
            return
        _keep(self.safety, msg)

    def wait_inputs_matched(self, timeout: float) -> None:
        """Wait until the driver's ``valve_command`` and ``estop`` readers are matched: it subscribes them
        volatile, so a command sent before would never reach it."""
        for publisher in (self.command_pub, self.estop_pub):
            self.wait_for(lambda p=publisher: p.get_subscription_count() >= 1, timeout, publisher.topic_name)

    def spin(self, seconds: float = 0.05) -> None:
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.01)

    def wait_for(self, predicate: Callable[[], bool], timeout: float, what: str) -> None:
        deadline = time.monotonic() + timeout
        while time.monotonic() < deadline:
            rclpy.spin_once(self.node, timeout_sec=0.01)
            if predicate():
                return
            gone = self.exited()
            if gone:
                raise AssertionError(f"{gone} while waiting for {what}")
        raise AssertionError(f"timed out after {timeout} s waiting for {what}")

    def exited(self) -> str:
        """Return why the driver under test is gone — its exit code and last output lines — or ""."""
        failed = {} if self.driver is None else self.driver.failed()
        if not failed:
            return ""
        name, code = next(iter(failed.items()))
        lines = [line for line in self.driver.log_text(name).splitlines() if line.strip()][-3:]
        said = " | ".join(line[-200:] for line in lines) or "no output"
        return f"the driver exited with code {code} ({said})"

    def command(self, volts: list[float], t_ns: int | None = None, names: list[str] | None = None) -> None:
        """Publish a valve command answering sample ``t_ns`` (default: the newest joint_states heard, as a
        controller answers; a realtime driver refuses commands for samples it published too long ago)."""
        if t_ns is None:
            t_ns = stamp_ns(self.joint[-1]) if self.joint else 0
        msg = ValveCommand()
        msg.header.stamp.sec, msg.header.stamp.nanosec = divmod(t_ns, 1_000_000_000)
        msg.name = list(topics.JOINT_NAMES) if names is None else names
        msg.voltage = [float(v) for v in volts]
        self.command_pub.publish(msg)

    def status(self, name_part: str) -> Any:
        for array in reversed(self.diagnostics):
            for status in array.status:
                if name_part in status.name:
                    return status
        return None

    def reset_estop(self, expect_success: bool = True) -> str:
        from conftest import call_service

        result = call_service(self.node, Trigger, topics.ESTOP_RESET, Trigger.Request())
        assert result is not None and result.success == expect_success, result
        return str(result.message)


def _keep(store: list[Any], msg: Any, keep: int = 400) -> None:
    store.append(msg)
    if len(store) > keep:
        del store[: len(store) - keep]
