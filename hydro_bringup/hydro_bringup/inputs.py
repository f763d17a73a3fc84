"""A chain node's inputs over rclpy.

Raw subscriptions feeding a :class:`~hydro_bringup.stamp_sync.StampSync`, the driver's safety state holding
the node's block, and inputs going stale.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Sequence
from typing import Any

from diagnostic_msgs.msg import DiagnosticStatus
from hydro_msgs.msg import SafetyState
from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node

from hydro import topics
from hydro.safety.hold import NewestStates
from hydro.safety.valves import Commander
from hydro_bringup.attributed import AttributedReader, destroy_shadow_node
from hydro_bringup.diagnostics import OK, WARN, diagnostic, diagnostic_array
from hydro_bringup.messages import safety_status_from
from hydro_bringup.parameters import Param
from hydro_bringup.qos import CHAIN_READER_QOS, SAFETY_READER_QOS
from hydro_bringup.restart import OLD, RESTART, DriverEpoch
from hydro_bringup.stamp_sync import StampSync, stamp_ns


class Restarts:
    """A node's watch for a restarted driver.

    What counts as one: :class:`hydro_bringup.restart.DriverEpoch`. On a restart it logs why, runs
    ``on_restart`` — the node re-initialises its block exactly as at its first sample — and applies the new
    driver's safety states to the node's ``Freeze``. The driver's inputs (:func:`subscribe_to_sync` with
    ``restarts``) and ``safety_state`` (:func:`subscribe_safety`) report here.
    """

    def __init__(self, node: Node, period: float, on_restart: Callable[[], None]) -> None:
        self.epoch = DriverEpoch(round(period * 1e9))
        self._node, self._on_restart = node, on_restart
        #: applies one safety state (stamp, status) to the node's Freeze (set by subscribe_safety)
        self.apply_state: Callable[[int, Any], None] | None = None

    def sample(self, name: str, t_ns: int) -> bool:
        """Whether to use a sample of driver input ``name`` (after the restart it shows, if it does)."""
        verdict, states = self.epoch.sample(name, t_ns)
        if verdict == RESTART:
            self.restart(states)
        return verdict != OLD

    def restart(self, states: Sequence[tuple[int, Any]]) -> None:
        """Log the restart, re-initialise the node and apply the new driver's safety ``states``."""
        self._node.get_logger().warning(
            f"the driver restarted ({self.epoch.reason}): a new start, re-initialised as at the first "
            f"sample ({self.epoch.restarts} restarts so far)"
        )
        self._on_restart()
        if self.apply_state is not None:
            for stamp, status in states:
                self.apply_state(stamp, status)


def subscribe_to_sync(
    node: Node,
    sync: StampSync,
    name: str,
    msg_type: Any,
    topic: str,
    convert: Callable[[Node, bytes], tuple[int, Any] | None],
    restarts: Restarts | None = None,
    pin_silence: Callable[[], float] | None = None,
) -> Any:
    """Subscribe ``topic`` (raw CDR bytes, the chain QoS) as input ``name`` of ``sync``.

    ``convert(node, data)`` gives ``(stamp [ns], value)`` or None for a message to drop (it warns). Given
    ``restarts``, the input is the driver's: its stamps show a restarted driver (:class:`Restarts`). Given
    ``pin_silence`` (another controller's output: the upstream reference or set-point), the input is
    pinned to one publisher (:class:`Pin`): the first one heard holds it until it has been silent for
    ``pin_silence()`` [s]; any other's messages are refused, counted and reported, never mixed in.
    """

    def callback(data: bytes) -> None:
        converted = convert(node, data)
        if converted is None:
            return
        if restarts is not None and not restarts.sample(name, converted[0]):
            return  # the driver before a restart, arriving late
        sync.offer(name, converted[0], converted[1])

    if pin_silence is not None:
        pin = Pin(node, name, msg_type, topic, callback, pin_silence)
        sync.sources[name] = pin.reader.doorbell
        pins(sync)[name] = pin
        return pin.reader.doorbell
    subscription = node.create_subscription(msg_type, topic, callback, CHAIN_READER_QOS, raw=True)
    sync.sources[name] = subscription
    return subscription


def pins(sync: StampSync) -> dict[str, Pin]:
    """The pinned inputs of ``sync``'s node, by input name."""
    found: dict[str, Pin] = sync.pins
    return found


class Pin:
    """One upstream publisher at a time on a controller's input.

    ``hydro.safety.valves.Commander``'s rule with the node's ``stale_timeout`` as its silence: every other
    participant of the domain can publish a ``task_reference``, ``position_reference`` or ``joint_setpoint``
    (a rogue task reference at 2 × f_r pushed 2579 N, stopped only by the force limit). Read with the
    publisher's GID (:class:`hydro_bringup.attributed.AttributedReader`); a sample whose GID the twin reader
    could not give is not used.
    """

    def __init__(
        self,
        node: Node,
        name: str,
        msg_type: Any,
        topic: str,
        use: Callable[[bytes], None],
        silence: Callable[[], float],
    ) -> None:
        self._use, self._silence = use, silence
        self.claim = Commander(silence(), topic=name)
        self.reader = AttributedReader(node, msg_type, topic, CHAIN_READER_QOS, self._on_message)
        self.why = ""  #: why the last refused message was refused
        node.__dict__.setdefault("_hydro_pins", []).append(self)

    def _on_message(self, data: bytes, gid: bytes) -> None:
        claim = self.claim
        claim.silence_s = self._silence()
        now = time.monotonic()
        if gid == claim.claim:
            name = claim.claim_name
        else:  # another publisher: named in the refusal when discovery knows it (looked up at most 2/s)
            name = claim.foreign_names.get(gid, "") or self.reader.name_of(gid)
        why = claim.take(gid, now, name)
        if why:
            self.why = why
            return
        if not claim.claim_name:
            claim.claim_name = self.reader.name_of(gid)
        self._use(data)

    def destroy(self) -> None:
        """Destroy the pin's publisher-attributed reader."""
        self.reader.destroy()


def destroy_pins(node: Node) -> None:
    """Destroy the pinned readers of ``node`` and their hidden node (``hydro_bringup.spinning`` does)."""
    for pin in node.__dict__.pop("_hydro_pins", []):
        pin.destroy()
    destroy_shadow_node(node)


def subscribe_safety(
    node: Node,
    freeze: Any,
    period: float,
    on_change: Callable[[], None] | None = None,
    restarts: Restarts | None = None,
) -> Any:
    """Keep ``freeze`` (a ``hydro.safety.hold.Freeze``) on the driver's ``safety_state``.

    The node holds its block while a stop holds, and while the valves are closed before any command was
    applied (from ``hydro.safety.hold.CLOSED_HOLD_AFTER_SAMPLES`` periods of ``period`` [s] after that state's
    stamp). Logs each start and end of a hold, and the first applied commands after samples held unpowered;
    ``on_change`` runs after them.

    Read twice, transient-local and volatile (:data:`hydro_bringup.qos.SAFETY_READER_QOS`: a default-QoS
    driver reaches only the second, quietly refused by the first), each state once and never an older one
    after a newer, whichever reader brought it (``hydro.safety.hold.NewestStates``). Given ``restarts``, a
    state that shows a restarted driver re-initialises the node first (:class:`Restarts`).
    """
    states = NewestStates()
    freeze.period_ns = round(period * 1e9)

    def callback(msg: Any) -> None:
        status = safety_status_from(node, msg)
        if status is None:
            return
        stamp = stamp_ns(msg.header)
        if restarts is None:
            if states.fresh(stamp, status):
                apply(stamp, status)
            return
        restart, taken = restarts.epoch.state(stamp, status)
        if restart:
            restarts.restart(taken)
        else:
            for state in taken:
                apply(*state)

    def apply(stamp: int, status: Any) -> None:
        unpowered, held, undone = freeze.unpowered, freeze.held, freeze.undone
        changed = freeze.update(status, stamp)
        if freeze.undone > undone:
            node.get_logger().warning(
                f"undid {freeze.undone - undone} steps taken before the driver's safety_state was heard: it "
                f"says no command was applied yet ({status.reason}), so they integrated against an arm "
                "that could not move"
            )
        if changed:
            if freeze.holding:
                node.get_logger().warning(f"holding at the values in force: {status.reason}")
            else:
                node.get_logger().info(f"resuming from the values in force ({freeze.held} samples held)")
        elif unpowered and not freeze.unpowered and not freeze.holding and held:
            node.get_logger().info(
                f"valve commands applied: stepping on from the values in force ({held} samples held "
                "while the valves were closed)"
            )
        if changed and on_change is not None:
            on_change()

    if restarts is not None:
        restarts.apply_state = apply

    quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
    return [
        node.create_subscription(SafetyState, topics.SAFETY_STATE, callback, qos, event_callbacks=quiet)
        for qos in SAFETY_READER_QOS
    ]


class Staleness:
    """Watches the inputs of a :class:`StampSync` for inputs going stale.

    An input that has delivered no new stamp for ``timeout()`` wall seconds is stale. Reports on
    ``diagnostics`` (WARN naming the inputs, OK when fresh again, also once a second while nothing changes;
    given the node's ``freeze``, a second status ``<node>: hold``, WARN while a stop or unpowered valves hold
    the node: ``hydro.safety.hold.Freeze.report``; given the node's ``restarts``, the driver restarts it took
    as new starts and why the last, as values ``driver_restarts`` and ``last_driver_restart`` of the inputs
    status) and calls ``on_stale(names)`` at every check while any input is stale, so the node can hold its
    safe output. Inputs never heard yet are reported as awaited, not stale (a node that has not started has no
    output to make safe).
    """

    def __init__(
        self,
        node: Node,
        sync: StampSync,
        timeout: Callable[[], float],
        diagnostics: Any,
        on_stale: Callable[[list[str]], None] | None = None,
        check_period: float = 0.05,
        freeze: Any = None,
        restarts: Restarts | None = None,
    ) -> None:
        self._node, self._sync, self._timeout = node, sync, timeout
        self._restarts = restarts
        self._diagnostics, self._on_stale = diagnostics, on_stale
        self._freeze = freeze  #: a hydro.safety.hold.Freeze: its hold is reported beside the inputs
        self.stale: list[str] = []
        self._last_report = -math.inf
        self._reported: tuple[object, ...] | None = None
        node.create_timer(check_period, self.check)

    def check(self) -> None:
        """Find the stale inputs, call ``on_stale`` while any is, and report on change or once a second."""
        now = time.monotonic()
        timeout = self._timeout()
        heard = self._sync.fresh_wall
        self.stale = [n for n in self._sync.inputs if n in heard and now - heard[n] > timeout]
        awaited = [n for n in self._sync.inputs if n not in heard]
        if self.stale and self._on_stale is not None:
            self._on_stale(self.stale)
        hold = None if self._freeze is None else self._freeze.report(self._sync.done_ns)
        state = (*self.stale, "|", *awaited, "|", hold is not None and hold[0])
        if state != self._reported or now - self._last_report >= 1.0:
            self._reported, self._last_report = state, now
            # stamped with the last sample answered; 0 (ROS: time unknown) before the first, never negative
            stamp = max(self._sync.done_ns, 0)
            statuses = [self.status(awaited, timeout)]
            if hold is not None:
                holding, message = hold
                statuses.append(
                    diagnostic(f"{self._node.get_name()}: hold", WARN if holding else OK, message)
                )
            self._diagnostics.publish(diagnostic_array(statuses, stamp))

    def _matched(self, name: str) -> int:
        source = self._sync.sources.get(name)
        return -1 if source is None else _matched_publishers(source)

    def status(self, awaited: Sequence[str], timeout: float) -> DiagnosticStatus:
        """Return the ``<node>: inputs`` status: stale, refusing a foreign publisher, waiting or fresh."""
        name = f"{self._node.get_name()}: inputs"
        values: dict[str, object] = {"last_sample_ns": self._sync.done_ns, "computed": self._sync.computed}
        if self._restarts is not None and self._restarts.epoch.restarts:
            values["driver_restarts"] = self._restarts.epoch.restarts
            values["last_driver_restart"] = self._restarts.epoch.reason
        refusing = []
        for input_name, pin in pins(self._sync).items():
            values[f"pinned_{input_name}"] = pin.claim.claim_label()
            values[f"refused_foreign_{input_name}"] = pin.claim.refused_foreign
            if time.monotonic() - pin.claim.last_refused_at <= 1.0:
                refusing.append(f"{pin.claim.refused_foreign} refused {pin.why}")
        if self.stale:
            # how many publishers each stale input's reader is matched with: 0 while its writer is alive
            # means the middleware lost the match (not a silent upstream node)
            matched = {n: self._matched(n) for n in self.stale}
            values.update({f"matched_publishers_{n}": m for n, m in matched.items() if m >= 0})
            named = ", ".join(
                n if matched[n] < 0 else f"{n} ({matched[n]} publishers matched)" for n in self.stale
            )
            return diagnostic(name, WARN, f"stale (no new sample for {timeout} s): {named}", values)
        if refusing:
            said = "; ".join(refusing)
            return diagnostic(name, WARN, f"another publisher on a pinned input: {said}", values)
        if awaited:
            return diagnostic(name, OK, f"waiting for {', '.join(awaited)}", values)
        return diagnostic(name, OK, "inputs fresh", values)


def _matched_publishers(subscription: Any) -> int:
    """Publishers matched with ``subscription`` (-1: not an rclpy subscription, or destroyed)."""
    try:
        return int(subscription.get_publisher_count())
    except (AttributeError, RuntimeError):  # not a subscription; a destroyed one (rclpy's InvalidHandle)
        return -1


def stale_timeout_param() -> Param:
    """Return the ``stale_timeout`` parameter: wall time without a new input sample before it is stale."""
    return Param(
        "stale_timeout",
        0.5,
        "wall time without a new input sample before the input is stale [s]",
        (0.01, 60.0),
    )
