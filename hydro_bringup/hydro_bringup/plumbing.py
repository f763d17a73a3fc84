"""What every hydro node shares: validated parameters, checked messages, one sample per stamp, staleness,
diagnostics, main().

Nodes stay thin: they declare their parameters as :class:`Param` specs and hand a ``configure`` callable
that builds the core block from the values (raising ``ValueError`` with the reason on a bad value). The same
callable validates at start and on every change; a refused change leaves the node running on the old
configuration.
"""

from __future__ import annotations

import contextlib
import gc
import math
import os
import signal
import sys
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rcl_interfaces.msg import FloatingPointRange, IntegerRange, ParameterDescriptor, SetParametersResult
from rclpy.duration import Duration
from rclpy.exceptions import InvalidParameterTypeException, InvalidParameterValueException
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from hydro.base.supervisor import SUPERVISOR_ENV

WARN_THROTTLE_S = 2.0

#: QoS of every chain topic (docs/graph.md): reliable, volatile. The depth is the writer's history: what a
#: reliable reader that falls behind (the recorder, a test probe on a busy machine) can still be re-sent;
#: with depth 10 such a reader lost samples, and with 1000 the recorder lost up to 25 % of a 10 s lockstep run
#: once the chain ran at real-time priority (seconds behind at the end). 10 000 periods = 20 s at T = 2 ms.
#: (KEEP_ALL is no way out: the middleware refuses the publish once ~10 000 samples wait — an exception in
#: the node — and a reader that refused samples for a full history was not re-sent them, measured.)
#: Transient-local: a reader that matches late (the recorder, whose discovery of each publisher can finish
#: after the first samples: bags lacked the first ~140 samples of task_reference, 1 run in 3) is handed
#: what was published before; the chain nodes' own readers are volatile and get nothing old.
CHAIN_DEPTH = 10_000
CHAIN_QOS = QoSProfile(
    depth=CHAIN_DEPTH, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)
#: QoS of the chain nodes' own subscriptions: the reader keeps the newest 8 samples. A node never needs an
#: older one (it computes the newest complete stamp; lockstep has one or two in flight), and when it falls
#: behind in realtime a deep reader queue would make it work through a backlog of stale samples, the chain
#: latency growing without bound (p99 0.3 s at T = 2 ms with depth 1000) instead of skipping to the present.
CHAIN_READER_QOS = QoSProfile(
    depth=8, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE
)


#: QoS of the driver's ``safety_state``: reliable, transient-local, the newest only — a latched state: a node
#: that starts (or matches) late is handed the state in force.
SAFETY_QOS = QoSProfile(
    depth=1, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
)


@dataclass(frozen=True)
class Param:
    """A ROS parameter with its description and (optional) range, as ``ros2 param describe`` shows it.

    ``retune``: while running, a change must stay within ``hydro.safety.RETUNE_FACTOR`` of the value the
    node started with (controller gains: nobody on the domain loosens them to absurd values).
    """

    name: str
    default: Any
    description: str
    range: tuple[float, float] | None = None
    read_only: bool = False
    retune: bool = False

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(name=self.name, description=self.description, read_only=self.read_only)
        if self.range is not None:
            lo, hi = self.range
            if isinstance(self.default, bool) or not isinstance(self.default, int | float):
                raise TypeError(f"range given for non-numeric parameter {self.name}")
            if isinstance(self.default, int):
                d.integer_range = [IntegerRange(from_value=int(lo), to_value=int(hi), step=1)]
            else:
                d.floating_point_range = [
                    FloatingPointRange(from_value=float(lo), to_value=float(hi), step=0.0)
                ]
        return d


class Parameters:
    """Declares ``specs`` on ``node``; ``configure(values)`` validates and applies, at start and on change."""

    def __init__(
        self, node: Node, specs: Sequence[Param], configure: Callable[[dict[str, Any]], None]
    ) -> None:
        self._node = node
        self._configure = configure
        for spec in specs:
            declare(node, spec.name, spec.default, spec.descriptor())
        self.values: dict[str, Any] = {s.name: node.get_parameter(s.name).value for s in specs}
        #: the values the node started with, of the parameters retuned only within a factor of them
        self.start: dict[str, Any] = {s.name: self.values[s.name] for s in specs if s.retune}
        configure(
            dict(self.values)
        )  # a bad start-up value raises: the node refuses to start, with the reason
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, params: list[Parameter]) -> SetParametersResult:
        from hydro.safety import check_retune

        candidate = dict(self.values)
        candidate.update({p.name: p.value for p in params if p.name in candidate})
        try:
            for name, start in self.start.items():
                if candidate[name] != self.values[name]:
                    starts, values = _floats(start), _floats(candidate[name])
                    if len(starts) != len(values):
                        raise ValueError(f"{name} must keep {len(starts)} entries, got {len(values)}")
                    for i, (a, b) in enumerate(zip(starts, values, strict=True)):
                        check_retune(name if len(starts) == 1 else f"{name}[{i}]", a, b)
            self._configure(candidate)
        except (ValueError, TypeError) as exc:
            self._node.get_logger().warning(f"refused parameter change: {exc}")
            return SetParametersResult(successful=False, reason=str(exc))
        self.values = candidate
        return SetParametersResult(successful=True)


def _floats(value: Any) -> list[float]:
    """A parameter value as a list of floats (a double array comes as a list or an ``array.array``)."""
    if isinstance(value, str | bytes):
        raise ValueError(f"expected numbers, got {value!r}")
    return [float(v) for v in value] if hasattr(value, "__len__") else [float(value)]


_TYPE_NAMES = {
    bool: "a boolean", int: "an integer", float: "a floating-point number",
    str: "a string",
}  # fmt: skip


def declare(node: Node, name: str, default: Any, descriptor: ParameterDescriptor) -> Any:
    """``node.declare_parameter`` with a one-line ``ValueError`` naming the parameter and the rule when the
    value given at start (``--ros-args -p``, a parameter file) is out of range or of the wrong type."""
    try:
        return node.declare_parameter(name, default, descriptor).value
    except InvalidParameterValueException:
        rule = "is invalid"
        if descriptor.floating_point_range:
            r = descriptor.floating_point_range[0]
            rule = f"must be within [{r.from_value:g}, {r.to_value:g}]"
        elif descriptor.integer_range:
            i = descriptor.integer_range[0]
            rule = f"must be an integer within [{i.from_value}, {i.to_value}]"
        raise ValueError(f"{name} {rule}{_given(node, name)}") from None
    except InvalidParameterTypeException:
        kind = type(default[0]) if isinstance(default, list) and default else type(default)
        wanted = _TYPE_NAMES.get(kind, kind.__name__)
        if isinstance(default, list):
            wanted = f"a list of {wanted.split(' ', 1)[1]}s"
        given = _given(node, name)
        override = getattr(node, "_parameter_overrides", {}).get(name)
        if kind is float and override is not None and isinstance(override.value, int | list):
            given += " (an integer: write it with a decimal point, e.g. 5.0)"
        raise ValueError(f"{name} must be {wanted}{given}") from None


def _given(node: Node, name: str) -> str:
    """', got VALUE' for the start-up value given for ``name`` (a ``--ros-args`` override), if known."""
    override = getattr(node, "_parameter_overrides", {}).get(name)  # rclpy keeps them on the node
    return "" if override is None else f", got {override.value!r}"


_LAST_WARNED: dict[tuple[int, str], float] = {}


def warn_throttled(
    node: Node, key: str, message: str | Callable[[], str], period: float = WARN_THROTTLE_S
) -> None:
    """Log a warning at most once per ``period`` [s] for each (node, ``key``).

    rclpy's own ``throttle_duration_sec`` inspects the caller's stack frame on every call (≈ 0.6 ms here,
    measured: a filter clamping every sample spent 690 µs a period in it), far too slow for a per-sample path;
    this costs a dict lookup. ``message`` may be a callable, built only when the warning is logged.
    """
    now = time.monotonic()
    slot = (id(node), key)
    if now - _LAST_WARNED.get(slot, -math.inf) >= period:
        _LAST_WARNED[slot] = now
        node.get_logger().warning(message() if callable(message) else message)


def checked_array(
    node: Node, values: Iterable[float], size: int, what: str, *, topic: str
) -> np.ndarray | None:
    """``values`` as a float64 array if it has ``size`` finite entries, else None and a throttled warning."""
    array = np.asarray(list(values), dtype=float)
    if array.shape != (size,):
        warn_throttled(
            node, f"dropped {topic}", f"dropped {topic}: {what} has {array.size} entries, expected {size}"
        )
        return None
    if not np.all(np.isfinite(array)):
        warn_throttled(node, f"dropped {topic}", f"dropped {topic}: {what} is not finite ({array.tolist()})")
        return None
    return array


def stamp_ns(header: Any) -> int:
    return int(header.stamp.sec) * 1_000_000_000 + int(header.stamp.nanosec)


def set_stamp(header: Any, t_ns: int, frame_id: str = "") -> None:
    header.stamp.sec, header.stamp.nanosec = divmod(int(t_ns), 1_000_000_000)
    header.frame_id = frame_id


def diagnostic(
    name: str, level: bytes, message: str, values: Mapping[str, object] | None = None, hardware_id: str = ""
) -> DiagnosticStatus:
    status = DiagnosticStatus(level=level, name=name, message=message, hardware_id=hardware_id)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in (values or {}).items()]
    return status


def diagnostic_array(statuses: Sequence[DiagnosticStatus], t_ns: int) -> DiagnosticArray:
    array = DiagnosticArray()
    set_stamp(array.header, t_ns)
    array.status = list(statuses)
    return array


# DiagnosticStatus levels are `byte` constants (b"\x00" …) in rclpy.
OK, WARN, ERROR, STALE = (
    DiagnosticStatus.OK,
    DiagnosticStatus.WARN,
    DiagnosticStatus.ERROR,
    DiagnosticStatus.STALE,
)


#: What a node publishes for one sample: (publisher, message) pairs, in publication order. A message may be
#: a callable returning it: it is built only after the pairs before it went out (the chain output first,
#: diagnostics built while the next node already works).
Outputs = Sequence[tuple[Any, Any]]


class StampSync:
    """One sample per control period (docs/graph.md): fire ``compute`` once per stamp when every input has it.

    :meth:`offer` keeps the last :attr:`HISTORY` stamps per input. When a message completes a stamp t_k
    (every input holds it), ``compute(t_k, values)`` runs (values by input name), its outputs are published
    and cached, and every stamp up to t_k is dropped: samples older than the last computed one are
    discarded. A complete set of inputs again at the stamp already computed (the lockstep driver's
    re-send) re-publishes the cached outputs instead (or ``resend(t_k)``), so state steps exactly once per
    stamp. ``compute`` may return None to publish nothing (and leave the stamp open: a re-send of it asks
    again).

    In lockstep only one stamp is ever in flight, so this is docs/graph.md's "latest message per input" rule;
    the short history matters in realtime, where a downstream input (a reference) arrives a chain latency
    after the driver's newer samples: holding only the latest joint state there would never match it.
    """

    HISTORY = 64  #: stamps kept per input (0.13 s at T = 2 ms)

    def __init__(
        self,
        inputs: Sequence[str],
        compute: Callable[[int, dict[str, Any]], Outputs | None],
        resend: Callable[[int], Outputs] | None = None,
    ) -> None:
        self.inputs = tuple(inputs)
        self._compute = compute
        self._resend = resend  #: what to re-publish for a stamp already computed (default: its outputs)
        self._held: dict[str, dict[int, Any]] = {name: {} for name in self.inputs}
        self.newest: dict[str, int] = {}  #: newest stamp seen per input [ns]
        self.fresh_wall: dict[str, float] = {}  #: monotonic time the newest stamp arrived, per input
        self.done_ns = -1  #: stamp of the last computed sample [ns]
        self.cached: Outputs = ()
        self.computed = 0  #: number of samples computed
        self.republished = 0  #: number of cached re-publications

    def offer(self, name: str, t_ns: int, value: Any) -> None:
        if t_ns > self.newest.get(name, -1):
            self.newest[name] = t_ns
            self.fresh_wall[name] = time.monotonic()
        if t_ns < self.done_ns or name not in self._held:
            return
        held = self._held[name]
        held[t_ns] = value
        if len(held) > self.HISTORY:
            del held[min(held)]
        if not all(t_ns in self._held[n] for n in self.inputs):
            return
        values = {n: self._held[n][t_ns] for n in self.inputs}
        if t_ns == self.done_ns:
            self._drop_through(t_ns)
            self.republished += 1
            _publish(self.cached if self._resend is None else self._resend(t_ns))
            return
        outputs = self._compute(t_ns, values)
        if outputs is None:
            return  # the inputs stay held: the next offer of this stamp (a re-send) asks again
        self._drop_through(t_ns)
        self.done_ns = t_ns
        self.computed += 1
        self.cached = _publish(outputs)

    def retire(self, name: str) -> None:
        """Stop waiting for input ``name`` (a node that needed it only to start); later offers are ignored."""
        self.inputs = tuple(n for n in self.inputs if n != name)
        self._held.pop(name, None)
        self.newest.pop(name, None)
        self.fresh_wall.pop(name, None)

    def _drop_through(self, t_ns: int) -> None:
        for n in self.inputs:
            held = self._held[n]
            for stamp in [s for s in held if s <= t_ns]:
                del held[stamp]


def subscribe_to_sync(
    node: Node,
    sync: StampSync,
    name: str,
    msg_type: Any,
    topic: str,
    convert: Callable[[Node, bytes], tuple[int, Any] | None],
) -> Any:
    """Subscribe ``topic`` (raw CDR bytes, the chain QoS) as input ``name`` of ``sync``.

    ``convert(node, data)`` gives ``(stamp [ns], value)`` or None for a message to drop (it warns).
    """

    def callback(data: bytes) -> None:
        converted = convert(node, data)
        if converted is not None:
            sync.offer(name, converted[0], converted[1])

    return node.create_subscription(msg_type, topic, callback, CHAIN_READER_QOS, raw=True)


def subscribe_safety(node: Node, freeze: Any, on_change: Callable[[], None] | None = None) -> Any:
    """Keep ``freeze`` (a :class:`hydro.safety.Freeze`) on the driver's ``safety_state``: the node holds its
    block while a stop holds. Logs each start and end of a hold; ``on_change`` runs after them."""
    from hydro_msgs.msg import SafetyState
    from rclpy.event_handler import SubscriptionEventCallbacks

    from hydro import topics
    from hydro.safety import NewestStates
    from hydro_bringup.any_driver import SAFETY_READER_QOS
    from hydro_bringup.messages import safety_status_from

    states = NewestStates()  # each state once, in order, whichever of the two readers brought it

    def callback(msg: Any) -> None:
        status = safety_status_from(node, msg)
        if status is None or not states.fresh(stamp_ns(msg.header), status):
            return
        if freeze.update(status):
            if freeze.holding:
                node.get_logger().warning(f"holding at the values in force: {status.reason}")
            else:
                node.get_logger().info(f"resuming from the values in force ({freeze.held} samples held)")
            if on_change is not None:
                on_change()

    # read twice, transient-local and volatile: a default-QoS driver reaches the second only (and says so
    # to the first, quietly: hydro_bringup.any_driver)
    quiet = SubscriptionEventCallbacks(incompatible_qos=lambda _event: None)
    return [
        node.create_subscription(SafetyState, topics.SAFETY_STATE, callback, qos, event_callbacks=quiet)
        for qos in SAFETY_READER_QOS
    ]


def _publish(outputs: Outputs) -> Outputs:
    """Publish in order (building deferred messages on the way); the outputs as published."""
    published = []
    for publisher, message in outputs:
        if callable(message):
            message = message()
        publisher.publish(message)
        published.append((publisher, message))
    return published


class Staleness:
    """Watches the inputs of a :class:`StampSync`: an input that has delivered no new stamp for
    ``timeout()`` wall seconds is stale. Reports on ``diagnostics`` (WARN naming the inputs, OK when fresh
    again, also once a second while nothing changes) and calls ``on_stale(names)`` at every check while any
    input is stale, so the node can hold its safe output. Inputs never heard yet are reported as awaited,
    not stale (a node that has not started has no output to make safe).
    """

    def __init__(
        self,
        node: Node,
        sync: StampSync,
        timeout: Callable[[], float],
        diagnostics: Any,
        on_stale: Callable[[list[str]], None] | None = None,
        check_period: float = 0.05,
    ) -> None:
        self._node, self._sync, self._timeout = node, sync, timeout
        self._diagnostics, self._on_stale = diagnostics, on_stale
        self.stale: list[str] = []
        self._last_report = -math.inf
        self._reported: tuple[str, ...] | None = None
        node.create_timer(check_period, self.check)

    def check(self) -> None:
        now = time.monotonic()
        timeout = self._timeout()
        heard = self._sync.fresh_wall
        self.stale = [n for n in self._sync.inputs if n in heard and now - heard[n] > timeout]
        awaited = [n for n in self._sync.inputs if n not in heard]
        if self.stale and self._on_stale is not None:
            self._on_stale(self.stale)
        state = (*self.stale, "|", *awaited)
        if state != self._reported or now - self._last_report >= 1.0:
            self._reported, self._last_report = state, now
            # stamped with the last sample answered; 0 (ROS: time unknown) before the first, never negative
            stamp = max(self._sync.done_ns, 0)
            self._diagnostics.publish(diagnostic_array([self.status(awaited, timeout)], stamp))

    def status(self, awaited: Sequence[str], timeout: float) -> DiagnosticStatus:
        name = f"{self._node.get_name()}: inputs"
        values = {"last_sample_ns": self._sync.done_ns, "computed": self._sync.computed}
        if self.stale:
            return diagnostic(
                name, WARN, f"stale (no new sample for {timeout} s): {', '.join(self.stale)}", values
            )
        if awaited:
            return diagnostic(name, OK, f"waiting for {', '.join(awaited)}", values)
        return diagnostic(name, OK, "inputs fresh", values)


def stale_timeout_param() -> Param:
    return Param(
        "stale_timeout",
        0.5,
        "wall time without a new input sample before the input is stale [s]",
        (0.01, 60.0),
    )


def spin_node(factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """``main()`` of every hydro node: init, spin on the EventsExecutor, clean shutdown on Ctrl-C/SIGTERM.

    A configuration error (``ValueError`` from start-up validation) ends the process with status 2 and the
    reason. A node that sets ``finished = True`` ends the spin and the process (status 0).
    """
    spin_nodes([factory], args)


REALTIME_PRIORITY = "realtime_priority"


def _declare_realtime_priority(node: Node) -> int:
    """Every hydro node's ``realtime_priority`` (read-only): 0 keeps the normal scheduler; 1–99 runs every
    thread of the process SCHED_FIFO at that priority once started (the highest of composed nodes)."""
    descriptor = ParameterDescriptor(
        description="0: normal scheduling; 1-99: SCHED_FIFO priority of every thread of this process once "
        "started (needs CAP_SYS_NICE or an rtprio limit; refused: normal scheduling, with a warning)",
        read_only=True,
        integer_range=[IntegerRange(from_value=0, to_value=99, step=1)],
    )
    return int(declare(node, REALTIME_PRIORITY, 0, descriptor))


STALL_REPORT = "stall_report"


def _declare_stall_report(node: Node) -> bool:
    """Every hydro node's ``stall_report`` (read-only): log the moments the node did not serve its inputs."""
    descriptor = ParameterDescriptor(
        description="record the moments this node's thread did not serve its inputs (garbage collections, "
        "callbacks and waits for a CPU over 2 ms) and log them on exit as [hydro-stall] lines "
        "(hydro.graph.stalls; the realtime graph and its benchmark turn it on)",
        read_only=True,
    )
    return bool(declare(node, STALL_REPORT, False, descriptor))


class StallMonitor:
    """Records when the spinning thread did not serve its inputs (:mod:`hydro.graph.stalls`): garbage
    collections, spins that used more than 2 ms of CPU, and waits for a CPU while runnable (the kernel's
    run delay of this thread). Costs a few microseconds per spin; off unless ``stall_report`` is set."""

    MAX_EVENTS = 10_000

    def __init__(self) -> None:
        from hydro.base.stalls import EVENT_THRESHOLD_NS

        self.threshold = EVENT_THRESHOLD_NS
        self.events: list[tuple[str, int, int, str]] = []  #: (kind, start ns, duration ns, detail)
        self._gc_start = 0
        self._schedstat: int | None = None
        with contextlib.suppress(OSError):
            self._schedstat = os.open("/proc/thread-self/schedstat", os.O_RDONLY)
        gc.callbacks.append(self._on_gc)

    def _record(self, kind: str, start: int, duration: int, detail: str) -> None:
        if len(self.events) < self.MAX_EVENTS:
            self.events.append((kind, start, duration, detail))

    def _on_gc(self, phase: str, info: dict[str, int]) -> None:
        if phase == "start":
            self._gc_start = time.monotonic_ns()
            return
        duration = time.monotonic_ns() - self._gc_start
        if duration > self.threshold:
            self._record(
                "gc", self._gc_start, duration,
                f"generation {info.get('generation')}, {info.get('collected')} objects collected",
            )  # fmt: skip

    def _run_delay(self) -> int:
        if self._schedstat is None:
            return 0
        return int(os.pread(self._schedstat, 64, 0).split()[1])

    def spin_once(self, executor: Any, timeout: float) -> None:
        cpu, delay, start = time.thread_time_ns(), self._run_delay(), time.monotonic_ns()
        executor.spin_once(timeout_sec=timeout)
        cpu, delay = time.thread_time_ns() - cpu, self._run_delay() - delay
        if cpu > self.threshold:
            self._record("callback", start, cpu, "CPU time of one spin's callbacks")
        if delay > self.threshold:
            self._record("cpu_wait", start, delay, "runnable but waiting for a CPU")

    def report(self, node: Node) -> None:
        from hydro.base.stalls import StallEvent

        gc.callbacks.remove(self._on_gc)
        if self._schedstat is not None:
            os.close(self._schedstat)
        logger = node.get_logger()
        logger.info(f"stall report: {len(self.events)} events over {self.threshold / 1e6:g} ms")
        for kind, start, duration, detail in self.events:
            logger.info(StallEvent(node.get_name(), kind, start, duration / 1e6, detail).line())


def process_threads() -> list[int]:
    """Thread ids of this process (the middleware's threads included)."""
    return [int(tid) for tid in os.listdir("/proc/self/task")]


def _realtime_scheduling(node: Node, priority: int) -> None:
    """SCHED_FIFO at ``priority`` for every thread there is (threads started later inherit it): a chain
    node then runs the moment its input arrives instead of queueing behind the recorder, the task and the
    machine's other work — on a two-core machine the lockstep chain's wait per period, not its work."""
    changed = 0
    try:
        for tid in process_threads():
            with contextlib.suppress(ProcessLookupError):  # a thread that ended meanwhile
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(priority))
                changed += 1
    except PermissionError:
        node.get_logger().warning(
            f"{REALTIME_PRIORITY} {priority} refused (needs CAP_SYS_NICE or an rtprio limit, "
            "`ulimit -r`): running with normal scheduling"
        )
        _normal_scheduling()
        return
    node.get_logger().info(f"SCHED_FIFO priority {priority} on {changed} threads")


def _normal_scheduling() -> None:
    for tid in process_threads():
        with contextlib.suppress(OSError):
            os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0))


def supervisor_gone() -> bool:
    """True when a supervisor was named (``hydro.base.supervisor.SUPERVISOR_ENV``, set by the graph
    runner) and this process is no longer its child: the supervisor was killed (the node was handed to
    init or a subreaper). A node then stops as on SIGTERM, so none — a lockstep chain flat out at
    SCHED_FIFO — outlives its supervisor. (Not the kernel's parent-death signal: that fires when the
    *thread* that started the node ends, which a supervisor starting graphs from a worker thread would do.)"""
    pid = os.environ.get(SUPERVISOR_ENV, "")
    return pid.isdigit() and os.getppid() != int(pid)


class _StopRequest:
    """SIGINT/SIGTERM → ``requested`` (the spin loop ends within its 0.1 s timeout); a second one sets
    ``interrupted`` and raises KeyboardInterrupt (the hand-over is cut short)."""

    def __init__(self) -> None:
        self.requested = False
        self.interrupted = False
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, self._handle)

    def _handle(self, signum: int, _frame: object) -> None:
        if self.requested:
            self.interrupted = True
            raise KeyboardInterrupt
        self.requested = True


#: Longest a stopping node keeps taking messages that are still queued for it [s].
DRAIN_TIMEOUT_S = 30.0
#: A drain ends after this many consecutive non-blocking spins that took no message: every reader was empty.
DRAIN_EMPTY_SPINS = 3


def _drain(executor: Any, nodes: Sequence[Node]) -> None:
    """A node with ``progress()`` (the recorder: messages written) keeps taking what its readers already
    hold (acknowledged to the writers: nobody re-sends it) until its readers are empty: a few spins in a row
    that do not wait and take nothing. Not "until idle for a while": a publisher that keeps publishing (a
    graph stopped out of order) never leaves a reader idle for long when its messages arrive jittered by a
    loaded machine, and held the stop up for the whole timeout (a recorder SIGKILLed after 5 s in a test)."""
    counters = [n.progress for n in nodes if callable(getattr(n, "progress", None))]
    if not counters:
        return
    deadline = time.monotonic() + DRAIN_TIMEOUT_S
    empty = 0
    while empty < DRAIN_EMPTY_SPINS and time.monotonic() < deadline:
        before = sum(c() for c in counters)
        executor.spin_once(timeout_sec=0.0)
        empty = empty + 1 if sum(c() for c in counters) == before else 0


#: Longest a finished node waits for its subscribers to acknowledge what it published [s]. A dead subscriber
#: (a SIGKILLed process) holds the wait only until the middleware drops it: 2 s after its last announcement
#: with hydro's Fast DDS profile (hydro_bringup/config/fastdds.xml), 20 s with Fast DDS's default.
FLUSH_TIMEOUT_S = 10.0
#: Each wait for acknowledgements is this long [s], so that a second SIGINT/SIGTERM is handled in between.
FLUSH_SLICE_S = 0.1


def _flush(nodes: Sequence[Node], stop: _StopRequest | None = None) -> None:
    """Before a finished node's process ends: wait until every reliable subscriber (a recorder that fell
    behind) acknowledged everything published — a writer that is gone takes its unsent samples along.
    Bounded by :data:`FLUSH_TIMEOUT_S`; a second stop signal (``stop.interrupted``) cuts it short."""
    deadline = time.monotonic() + FLUSH_TIMEOUT_S
    waiting = [(node, publisher) for node in nodes for publisher in node.publishers]
    slice_ = Duration(nanoseconds=int(FLUSH_SLICE_S * 1e9))
    while waiting and time.monotonic() < deadline and not (stop is not None and stop.interrupted):
        waiting = [(n, p) for n, p in waiting if not p.wait_for_all_acked(slice_)]
    for node, publisher in waiting:
        node.get_logger().warning(f"{publisher.topic_name}: not every subscriber acknowledged")


def spin_nodes(factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> None:
    """:func:`spin_node` for several nodes composed in one process, on one executor."""
    from rclpy.experimental import EventsExecutor

    # Ctrl-C / SIGTERM end the spin, not the context: a stopped node still hands over what it published
    # (below) before its process ends; a second signal interrupts that
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # malformed --ros-args (rclpy's RCLInvalidROSArgsError is a RuntimeError)
        print(f"refusing to start: {str(exc).splitlines()[0]}", file=sys.stderr)
        raise SystemExit(2) from None
    stop = _StopRequest()
    nodes: list[Node] = []
    try:
        for factory in factories:
            nodes.append(factory())
        priority = max(_declare_realtime_priority(node) for node in nodes)
        monitor = StallMonitor() if any([_declare_stall_report(node) for node in nodes]) else None
    except (ValueError, TypeError) as exc:
        rclpy.logging.get_logger("hydro").error(f"refusing to start: {exc}")
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        raise SystemExit(2) from exc
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    # Everything allocated so far (rclpy, numba, numpy, the nodes) lives for the whole run: move it out of
    # the cyclic collector's reach, so the collections that still happen in callbacks scan only the few
    # objects made since, not the whole heap (a full collection here takes milliseconds: a missed period).
    gc.collect()
    gc.freeze()
    if priority > 0:  # after start-up: imports and compiling must not hold a CPU at real-time priority
        _realtime_scheduling(nodes[0], priority)
    try:
        # EventsExecutor.spin() does not return on SIGINT/SIGTERM (rclpy 7.1); spin_once() does.
        while not stop.requested and rclpy.ok() and not any(getattr(n, "finished", False) for n in nodes):
            if monitor is None:
                executor.spin_once(timeout_sec=0.1)
            else:
                monitor.spin_once(executor, 0.1)
            if supervisor_gone():
                nodes[0].get_logger().warning("the supervisor of this graph is gone: stopping")
                break
        if rclpy.ok():
            _drain(executor, nodes)
            _flush(nodes, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # The way out is not time-critical: normal scheduling, the nodes detached from the executor before
        # they go. (rclpy 7.1: a Ctrl-C within the first moments of spinning can still abort the process,
        # "Destroying callback manager with callbacks remaining" — 2 in 16 tries, none a second later.)
        if priority > 0:
            _normal_scheduling()
        if monitor is not None:
            monitor.report(nodes[0])
        for node in nodes:
            with contextlib.suppress(Exception):
                executor.remove_node(node)
        with contextlib.suppress(Exception):
            executor.shutdown(timeout_sec=1.0)
        for node in nodes:
            close = getattr(node, "close", None)
            if callable(close):
                close()
            node.destroy_node()
        rclpy.try_shutdown()
