"""The fault bench's probe (``hydro bench faults``, :mod:`hydro_bringup.fault_bench`).

An rclpy node that records what the driver and the chain publish and injects faults, as an operator's
tools would.

It reads the per-sample topics as raw bytes through the nodes' own codec (:mod:`hydro_bringup.messages`,
:mod:`hydro_bringup.wire`) and the driver's diagnostics and safety state as messages.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import WrenchStamped
from hydro_msgs.msg import (
    ActuatorState,
    CartesianReference,
    ControllerDiagnostics,
    SafetyState,
    ValveCommand,
)
from rcl_interfaces.srv import SetParameters
from rclpy.context import Context
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.publisher import Publisher
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions
from std_srvs.srv import Trigger

from hydro import topics
from hydro_bringup import wire
from hydro_bringup.messages import force_from, reference_from, valve_command_from
from hydro_bringup.stamp_sync import stamp_ns

EVENT_S = 30.0  #: wall time an expected reaction is given


def qos(reliable: bool = True, latched: bool = False, depth: int = 10_000) -> QoSProfile:
    """Return a QoS profile: reliable or best effort, transient-local (latched) or volatile, ``depth``."""
    return QoSProfile(
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def _stamped(msg: Any) -> tuple[int, Any]:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec, msg


#: what rclpy raises for an endpoint used after its destruction (a RuntimeError)
InvalidHandle = _rclpy.InvalidHandle


class Probe:
    """An rclpy node in this process, spun by a thread of its own, that records and injects.

    It records the driver's outputs (force, applied voltages, safety state, diagnostics) and the chain's
    commands, references and integrals, and injects. The per-sample topics arrive as raw bytes decoded by the
    nodes' own codec, on the EventsExecutor: a probe slower than the chain is re-sent what it missed by the
    chain's writers, whose threads run at the chain's priority (a probe of typed messages on the
    SingleThreadedExecutor slowed a lockstep chain to 0.03x real time on the loaded machine).
    """

    def __init__(self) -> None:
        self._context = Context()
        # no rclpy signal handler: Ctrl-C is Python's KeyboardInterrupt, which ends the bench with its graph
        # stopped (rclpy's would shut the context down and the bench would go on to its next case)
        rclpy.init(context=self._context, signal_handler_options=SignalHandlerOptions.NO)
        self.node = node = Node("fault_bench", context=self._context)
        self.lock = threading.Lock()
        self.dropped_events = 0  #: events of destroyed endpoints the executor handed over (see _spin)

        def force(data: bytes) -> tuple[int, float] | None:
            return force_from(node, data)

        def applied(data: bytes) -> tuple[int, list[float]]:
            msg = wire.decode(wire.ACTUATOR_STATE, data)
            return stamp_ns(msg.header), msg.applied_voltage.tolist()

        def command(data: bytes) -> tuple[int, list[float]] | None:
            got = valve_command_from(node, data)
            return None if got is None else (got[0], [float(v) for v in got[1]])

        def reference(data: bytes) -> tuple[int, list[float]] | None:
            got = reference_from(node, data, topics.POSITION_REFERENCE)
            return None if got is None else (got[0], [float(got[1].position[2])])

        def task_reference(data: bytes) -> tuple[int, list[float]] | None:
            """Decode a task reference's 12 numbers: position, velocity, acceleration, force."""
            got = reference_from(node, data, topics.TASK_REFERENCE)
            if got is None:
                return None
            ref = got[1]
            return got[0], [float(v) for v in (*ref.position, *ref.velocity, *ref.acceleration, *ref.force)]

        def integral(data: bytes) -> tuple[int, list[float]]:
            msg = wire.decode(wire.CONTROLLER_DIAGNOSTICS, data)
            return stamp_ns(msg.header), msg.integral.tolist()

        #: topic → (stamp ns, monotonic ns when heard, value or message)
        self.received: dict[str, list[tuple[int, int, Any]]] = {}
        raw: tuple[tuple[type[Any], str, Callable[[bytes], tuple[int, Any] | None]], ...] = (
            (WrenchStamped, topics.WRENCH, force),
            (ActuatorState, topics.ACTUATOR_STATES, applied),
            (ValveCommand, topics.VALVE_COMMAND, command),
            (CartesianReference, topics.POSITION_REFERENCE, reference),
            (CartesianReference, topics.TASK_REFERENCE, task_reference),
            (ControllerDiagnostics, topics.CONTROLLER_DIAGNOSTICS, integral),
        )
        for msg_type, topic, decode in raw:
            self.received[topic] = []
            node.create_subscription(msg_type, topic, self._keeper(topic, decode), qos(), raw=True)
        typed: tuple[tuple[type[Any], str, QoSProfile], ...] = (
            (DiagnosticArray, topics.DIAGNOSTICS, qos()),
            (SafetyState, topics.SAFETY_STATE, qos(latched=True, depth=100)),
        )
        for msg_type, topic, profile in typed:
            self.received[topic] = []
            node.create_subscription(msg_type, topic, self._keeper(topic, _stamped), profile)
        self._executor = EventsExecutor(context=self._context)
        self._executor.add_node(node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="fault-probe", daemon=True)
        self._thread.start()

    def _keeper(self, topic: str, decode: Callable[[Any], tuple[int, Any] | None]) -> Callable[[Any], None]:
        store = self.received[topic]

        def keep(data: Any) -> None:
            got = decode(data)
            if got is None:
                return
            store.append((int(got[0]), time.monotonic_ns(), got[1]))
            if len(store) > 200_000:
                del store[:100_000]

        return keep

    def _spin(self) -> None:
        while not self._stop.is_set():
            with self.lock:
                try:
                    self._executor.spin_once(timeout_sec=0.02)
                except InvalidHandle:
                    # an event queued for an endpoint destroyed meanwhile (a QoS-incompatibility event of a
                    # publisher a case is done with): rclpy's EventsExecutor still hands it over, and the
                    # exception killed this thread — the probe then heard nothing more (a whole run's cases
                    # failed on it). Only that event is lost.
                    self.dropped_events += 1

    def close(self) -> None:
        """Stop the spinning thread, destroy the node and shut its context down."""
        self._stop.set()
        self._thread.join(timeout=10.0)
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.shutdown(context=self._context)

    # -- what the driver said --------------------------------------------------------------------------
    def latest(self, topic: str) -> Any:
        """Return the last value or message heard on ``topic`` (None: none yet)."""
        store = self.received[topic]
        return store[-1][2] if store else None

    def force(self, since_stamp: int = -1) -> tuple[np.ndarray, np.ndarray]:
        """(stamps ns, force N) of the wrench samples stamped after ``since_stamp``, one per stamp."""
        seen: dict[int, float] = {}
        for stamp, _, f in list(self.received[topics.WRENCH]):
            if stamp > since_stamp:
                seen.setdefault(stamp, f)
        stamps = np.array(sorted(seen), dtype=np.int64)
        return stamps, np.array([seen[s] for s in stamps])

    def driver_values(self, status_name: str) -> dict[str, str]:
        """Return the values of the newest ``diagnostics`` status named ``status_name`` ({} if none)."""
        for _stamp, _, array in reversed(list(self.received[topics.DIAGNOSTICS])):
            for status in array.status:
                if status.name == status_name:
                    return {kv.key: kv.value for kv in status.values}
        return {}

    def wait(self, predicate: Callable[[], bool], timeout: float, what: str) -> float:
        """Wait until ``predicate()``; the wall seconds it took (TimeoutError naming ``what``)."""
        start = time.monotonic()
        while time.monotonic() - start < timeout:
            if predicate():
                return time.monotonic() - start
            time.sleep(0.005)
        raise TimeoutError(f"no {what} within {timeout:g} s ({self.heard()})")

    def heard(self) -> str:
        """Say what the probe has heard so far: messages per topic, matched publishers, its thread alive."""
        with self.lock:
            matched = {sub.topic_name: sub.get_publisher_count() for sub in self.node.subscriptions}
        counts = ", ".join(
            f"{topic} {len(store)} (publishers {matched.get('/' + topic, '?')})"
            for topic, store in self.received.items()
        )
        alive = "spinning" if self._thread.is_alive() else "its thread DEAD"
        return f"the probe heard {counts}; {alive}, {self.dropped_events} events of destroyed endpoints"

    def newest_stamp(self) -> int:
        """Return the stamp of the newest wrench sample heard [ns] (-1: none yet)."""
        store = self.received[topics.WRENCH]
        return store[-1][0] if store else -1

    def statuses_with(self, key: str) -> dict[str, dict[str, str]]:
        """The newest values of every ``diagnostics`` status (any node's) that has ``key``, by status name."""
        found: dict[str, dict[str, str]] = {}
        for _stamp, _, array in reversed(list(self.received[topics.DIAGNOSTICS])):
            for status in array.status:
                values = {kv.key: kv.value for kv in status.values}
                if key in values and status.name not in found:
                    found[status.name] = values
        return found

    # -- injections ------------------------------------------------------------------------------------
    def other_node(self, name: str) -> Node:
        """Return a second node in the probe's context.

        A publisher of its own GID: another participant's tool; its publishers need no spinning. Destroy it
        with :meth:`drop_node`.
        """
        with self.lock:
            return Node(name, context=self._context)

    def drop_node(self, node: Node) -> None:
        """Destroy a node made by :meth:`other_node`."""
        with self.lock:
            node.destroy_node()

    def publisher(self, msg_type: type[Any], topic: str, profile: QoSProfile) -> Publisher:
        """Return a publisher of the probe's node on ``topic``, once a subscriber has matched it."""
        with self.lock:
            publisher = self.node.create_publisher(msg_type, topic, profile)
        self.wait(lambda: publisher.get_subscription_count() >= 1, EVENT_S, f"subscriber of {topic}")
        return publisher

    def call(self, service_type: type[Any], name: str, request: Any, timeout: float = 60.0) -> Any:
        """A service call, sent again when its answer was lost (the requests here are idempotent)."""
        with self.lock:
            client = self.node.create_client(service_type, name)
        try:
            deadline = time.monotonic() + timeout
            self.wait(client.service_is_ready, timeout, f"service {name}")
            attempt = 0
            while time.monotonic() < deadline:
                attempt += 1
                future = client.call_async(request)
                until = time.monotonic() + 5.0 * attempt
                while not future.done() and time.monotonic() < min(until, deadline):
                    time.sleep(0.005)
                if future.done():
                    return future.result()
                client.remove_pending_request(future)
            raise TimeoutError(f"{name} did not answer in {timeout:g} s")
        finally:
            with self.lock:
                self.node.destroy_client(client)

    def set_parameter(self, node: str, name: str, value: object) -> tuple[bool, str]:
        """Set parameter ``name`` of ``node``; return whether it was accepted and the reason."""
        request = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        result = self.call(SetParameters, f"/{node}/set_parameters", request).results[0]
        return bool(result.successful), str(result.reason)

    def reset(self) -> tuple[bool, str]:
        """Call ``estop_reset``; return whether it succeeded and its message."""
        response = self.call(Trigger, topics.ESTOP_RESET, Trigger.Request())
        return bool(response.success), str(response.message)
