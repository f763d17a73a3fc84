"""``main()`` of every hydro node: start-up, spinning, real-time scheduling, stall records, the way out.

Start-up, spinning on the EventsExecutor, real-time scheduling, stall records, and the way out
(SIGINT/SIGTERM, a supervisor gone; drain and hand-over of what was published).
"""

from __future__ import annotations

import contextlib
import gc
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any

import rclpy
from rcl_interfaces.msg import IntegerRange, ParameterDescriptor
from rclpy.duration import Duration
from rclpy.executors import ExternalShutdownException
from rclpy.experimental.events_executor import EventsExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rclpy.utilities import ok, try_shutdown

from hydro.base.stalls import EVENT_THRESHOLD_NS, StallEvent
from hydro.base.supervisor import SUPERVISOR_ENV
from hydro_bringup.inputs import destroy_pins
from hydro_bringup.parameters import declare


def spin_node(factory: Callable[[], Node], args: list[str] | None = None) -> None:
    """``main()`` of every hydro node: init, spin on the EventsExecutor, clean shutdown on Ctrl-C/SIGTERM.

    A configuration error (``ValueError`` from start-up validation) ends the process with status 2 and the
    reason. A node that sets ``finished = True`` ends the spin and the process (status 0).
    """
    spin_nodes([factory], args)


REALTIME_PRIORITY = "realtime_priority"


def _declare_realtime_priority(node: Node) -> int:
    """Declare every hydro node's ``realtime_priority`` parameter (read-only) and return its value.

    0 keeps the normal scheduler; 1–99 runs every thread of the process SCHED_FIFO at that priority once
    started (the highest of composed nodes).
    """
    descriptor = ParameterDescriptor(
        description="0: normal scheduling; 1-99: SCHED_FIFO priority of every thread of this process once "
        "started (needs CAP_SYS_NICE or an rtprio limit; refused: normal scheduling, with a warning)",
        read_only=True,
        integer_range=[IntegerRange(from_value=0, to_value=99, step=1)],
    )
    return int(declare(node, REALTIME_PRIORITY, 0, descriptor))


MIDDLEWARE_PRIORITY = "middleware_priority"
#: Fast DDS (rmw_fastrtps_cpp, Jazzy's default middleware) names its threads ``dds.ev.N`` (timed events:
#: participant announcements, heartbeats, lease checks), ``dds.udp.PORT`` and ``dds.shm.PORT`` (receive),
#: ``dds.shm.wdog`` and ``dds.asyn.*`` (asynchronous sends). The Python threads keep their process's name.
MIDDLEWARE_THREAD_PREFIX = "dds."
MIDDLEWARE_CHECK_S = 1.0  #: how often a spinning process looks for middleware threads started later [s]


def _declare_middleware_priority(node: Node) -> int:
    """Declare every hydro node's ``middleware_priority`` parameter (read-only) and return its value.

    0 leaves the middleware's threads as the rest of the process; 1–99 runs them SCHED_FIFO at that
    priority (the highest of composed nodes).
    """
    descriptor = ParameterDescriptor(
        description="0: the middleware's threads scheduled as the rest of the process; 1-99: SCHED_FIFO "
        "priority of the middleware's threads (Fast DDS's dds.*: announcements, lease checks, receive, "
        "acknowledgements) from start-up on. Above a SCHED_FIFO chain they keep this process in the graph "
        "while the chain takes every CPU: a starved process misses its announcements and is dropped "
        "from the graph while alive (hydro_bringup/config/fastdds.xml: gone 2 s after the last one)",
        read_only=True,
        integer_range=[IntegerRange(from_value=0, to_value=99, step=1)],
    )
    return int(declare(node, MIDDLEWARE_PRIORITY, 0, descriptor))


class MiddlewareThreads:
    """Keeps the middleware's threads of this process at SCHED_FIFO ``priority``.

    The middleware's threads are :data:`MIDDLEWARE_THREAD_PREFIX`: those there are now, and at each
    :meth:`apply` those started since.
    """

    def __init__(self, node: Node, priority: int) -> None:
        self._node, self.priority = node, priority
        self._done: set[int] = set()
        self.refused = priority <= 0

    def apply(self) -> int:
        """Promote the middleware threads not promoted yet; the number promoted now."""
        if self.refused:
            return 0
        changed = 0
        for tid in process_threads():
            if tid in self._done or not _thread_name(tid).startswith(MIDDLEWARE_THREAD_PREFIX):
                continue
            try:
                os.sched_setscheduler(tid, os.SCHED_FIFO, os.sched_param(self.priority))
            except ProcessLookupError:  # a thread that ended meanwhile
                continue
            except PermissionError:
                self.refused = True
                self._node.get_logger().warning(
                    f"{MIDDLEWARE_PRIORITY} {self.priority} refused (needs CAP_SYS_NICE or an rtprio limit, "
                    "`ulimit -r`): the middleware's threads keep the process's scheduling"
                )
                return changed
            self._done.add(tid)
            changed += 1
        return changed


def _thread_name(tid: int) -> str:
    try:
        with open(f"/proc/self/task/{tid}/comm", encoding="utf-8") as comm:
            return comm.read().strip()
    except OSError:  # a thread that ended meanwhile
        return ""


STALL_REPORT = "stall_report"


def _declare_stall_report(node: Node) -> bool:
    """Every hydro node's ``stall_report`` (read-only): log the moments the node did not serve its inputs."""
    descriptor = ParameterDescriptor(
        description="record the moments this node's thread did not serve its inputs (garbage collections, "
        "callbacks and waits for a CPU over 2 ms) and log them on exit as [hydro-stall] lines "
        "(hydro.bench.stall_analysis; the realtime graph and its benchmark turn it on)",
        read_only=True,
    )
    return bool(declare(node, STALL_REPORT, False, descriptor))


class StallMonitor:
    """Records when the spinning thread did not serve its inputs (:mod:`hydro.bench.stall_analysis`).

    Garbage collections, spins that used more than 2 ms of CPU, and waits for a CPU while runnable (the
    kernel's run delay of this thread). Costs a few microseconds per spin; off unless ``stall_report`` is
    set.
    """

    MAX_EVENTS = 10_000

    def __init__(self) -> None:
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
        """Spin ``executor`` once, recording the spin if its callbacks or its wait for a CPU took too long."""
        cpu, delay, start = time.thread_time_ns(), self._run_delay(), time.monotonic_ns()
        executor.spin_once(timeout_sec=timeout)
        cpu, delay = time.thread_time_ns() - cpu, self._run_delay() - delay
        if cpu > self.threshold:
            self._record("callback", start, cpu, "CPU time of one spin's callbacks")
        if delay > self.threshold:
            self._record("cpu_wait", start, delay, "runnable but waiting for a CPU")

    def report(self, node: Node) -> None:
        """Stop recording and log the events recorded, one line each, on ``node``'s logger."""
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
    """Run every thread there is at SCHED_FIFO ``priority`` (threads started later inherit it).

    A chain node then runs the moment its input arrives instead of queueing behind the recorder, the task and
    the machine's other work — on a two-core machine the lockstep chain's wait per period, not its work.
    """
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
    """Return whether the supervisor that started this process is gone.

    True when a supervisor was named (``hydro.base.supervisor.SUPERVISOR_ENV``, set by the graph
    runner) and this process is no longer its child: the supervisor was killed (the node was handed to
    init or a subreaper). A node then stops as on SIGTERM, so none — a lockstep chain flat out at
    SCHED_FIFO — outlives its supervisor. (Not the kernel's parent-death signal: that fires when the
    *thread* that started the node ends, which a supervisor starting graphs from a worker thread would do.)
    """
    pid = os.environ.get(SUPERVISOR_ENV, "")
    return pid.isdigit() and os.getppid() != int(pid)


class _StopRequest:
    """SIGINT/SIGTERM → ``requested``; a second one → ``interrupted``.

    The first sets ``requested`` (the spin loop ends within its 0.1 s timeout); a second one sets
    ``interrupted`` and raises KeyboardInterrupt (the hand-over is cut short).
    """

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
    """Let nodes with ``progress()`` take what their readers already hold before the way out.

    A node with ``progress()`` (the recorder: messages written) keeps taking what its readers already
    hold (acknowledged to the writers: nobody re-sends it) until its readers are empty: a few spins in a row
    that do not wait and take nothing. Not "until idle for a while": a publisher that keeps publishing (a
    graph stopped out of order) never leaves a reader idle for long when its messages arrive jittered by a
    loaded machine, and held the stop up for the whole timeout (a recorder SIGKILLed after 5 s in a test).
    """
    counters: list[Callable[[], int]] = [
        progress for n in nodes if callable(progress := getattr(n, "progress", None))
    ]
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
    """Wait until every reliable subscriber acknowledged everything the nodes published.

    Before a finished node's process ends: wait until every reliable subscriber (a recorder that fell
    behind) acknowledged everything published — a writer that is gone takes its unsent samples along.
    Bounded by :data:`FLUSH_TIMEOUT_S`; a second stop signal (``stop.interrupted``) cuts it short.
    """
    deadline = time.monotonic() + FLUSH_TIMEOUT_S
    waiting = [(node, publisher) for node in nodes for publisher in node.publishers]
    slice_ = Duration(nanoseconds=int(FLUSH_SLICE_S * 1e9))
    while waiting and time.monotonic() < deadline and not (stop is not None and stop.interrupted):
        waiting = [(n, p) for n, p in waiting if not p.wait_for_all_acked(slice_)]
    for node, publisher in waiting:
        node.get_logger().warning(f"{publisher.topic_name}: not every subscriber acknowledged")


def _build(factory: Callable[[], Node]) -> Node:
    """Return ``factory()``, destroying a half-built node before its exception goes on.

    A node whose constructor raised after ``Node.__init__`` is destroyed before the exception goes on,
    never left to the garbage collector.

    Such a half-built node is unreachable but for the traceback's frames: finalized by whatever collection
    or reference drop frees it, its parameter services' Fast DDS readers are torn down in the middle of
    unrelated code, holding the GIL — the path that hung a test process for 18 minutes (docs/graph.md,
    "Shutting down").
    """
    try:
        return factory()
    except BaseException as exc:
        tb = exc.__traceback__
        while tb is not None:
            half_built = tb.tb_frame.f_locals.get("self")
            if isinstance(half_built, Node):
                with contextlib.suppress(Exception):
                    destroy_pins(half_built)
                with contextlib.suppress(Exception):  # Node.__init__ itself failed: nothing to destroy
                    half_built.destroy_node()
                break
            tb = tb.tb_next
        raise


def spin_nodes(factories: Sequence[Callable[[], Node]], args: list[str] | None = None) -> None:
    """:func:`spin_node` for several nodes composed in one process, on one executor."""
    # Ctrl-C / SIGTERM end the spin, not the context: a stopped node still hands over what it published
    # (below) before its process ends; a second signal interrupts that
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # malformed --ros-args (rclpy's RCLInvalidROSArgsError is a RuntimeError)
        print(f"refusing to start: {str(exc).splitlines()[0]}", file=sys.stderr)
        raise SystemExit(2) from None
    stop = _StopRequest()
    nodes: list[Node] = []
    # The imports' garbage, collected before any node exists: a node's subscriptions are matched as soon
    # as it is built (a realtime driver's clock starts on them), so nothing slow may come between building
    # and spinning — a full collection there (80-340 ms per process with six starting on two cores) left
    # every node a backlog of samples, the first commands tens of milliseconds old, the arm stepped on them.
    gc.collect()
    try:
        for factory in factories:
            nodes.append(_build(factory))
        priority = max(_declare_realtime_priority(node) for node in nodes)
        middleware = MiddlewareThreads(nodes[0], max(_declare_middleware_priority(node) for node in nodes))
        monitor = StallMonitor() if any([_declare_stall_report(node) for node in nodes]) else None
    except (ValueError, TypeError) as exc:
        rclpy.logging.get_logger("hydro").error(f"refusing to start: {exc}")
        for node in nodes:
            destroy_pins(node)
            node.destroy_node()
        try_shutdown()
        raise SystemExit(2) from exc
    executor = EventsExecutor()
    for node in nodes:
        executor.add_node(node)
    # Everything allocated so far (rclpy, numba, numpy, the nodes) lives for the whole run: move it out of
    # the cyclic collector's reach, so the collections that still happen in callbacks scan only the few
    # objects made since, not the whole heap (a full collection takes milliseconds: a missed period). Not
    # collected first (the imports' garbage was, above): building the nodes leaves next to none (0-7 objects
    # found by a collection here), and scanning everything for it took 30-80 ms per process.
    gc.freeze()
    if priority > 0:  # after start-up: imports and compiling must not hold a CPU at real-time priority
        _realtime_scheduling(nodes[0], priority)
    promoted = middleware.apply()  # after the line above, which sets every thread there is
    if promoted:
        nodes[0].get_logger().info(
            f"{MIDDLEWARE_THREAD_PREFIX}* middleware threads at SCHED_FIFO {middleware.priority} ({promoted})"
        )
    checked = time.monotonic()
    try:
        # EventsExecutor.spin() does not return on SIGINT/SIGTERM (rclpy 7.1); spin_once() does.
        while not stop.requested and ok() and not any(getattr(n, "finished", False) for n in nodes):
            if monitor is None:
                executor.spin_once(timeout_sec=0.1)
            else:
                monitor.spin_once(executor, 0.1)
            if not middleware.refused and time.monotonic() - checked >= MIDDLEWARE_CHECK_S:
                middleware.apply()
                checked = time.monotonic()
            if supervisor_gone():
                nodes[0].get_logger().warning("the supervisor of this graph is gone: stopping")
                break
        if ok():
            _drain(executor, nodes)
            _flush(nodes, stop)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # The way out is not time-critical: normal scheduling, the nodes detached from the executor before
        # they go. (rclpy 7.1: a Ctrl-C within the first moments of spinning can still abort the process,
        # "Destroying callback manager with callbacks remaining" — 2 in 16 tries, none a second later.)
        if priority > 0 or middleware.priority > 0:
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
            destroy_pins(node)
            node.destroy_node()
        try_shutdown()
