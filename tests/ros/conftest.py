"""Fixtures for tests that run real rclpy processes over DDS on this machine.

Each test session gets its own ROS domain (the caller's ``ROS_DOMAIN_ID`` when set) and localhost-only
discovery, so concurrent runs on a shared machine cannot hear each other; every process loads hydro's Fast
DDS profile (a dead process leaves the graph after 2 s).

Tests wait on events, never on time: a message is published only once the publisher has matched its
readers, a test's probe reads the chain's transient-local history (so it cannot miss the first samples
however late discovery finishes), a service call is repeated when its answer was lost. A probe that records
a running chain is spun by a thread of its own (:class:`Spinner`), never only between the test's steps: a
reader whose process stops taking samples stops acknowledging them once its cache is full (measured: a
reader not taken for 20 s at 2 kHz got 2 425 of 16 000 samples), and the writer loses them for it.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import subprocess
import sys
import threading
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest
from rclpy_guard import keep_for_context, live_nodes

from hydro.graph.processes import Graph, dds_environment

os.environ.setdefault("ROS_DOMAIN_ID", str(1 + os.getpid() % 100))
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_LOG_DIR", str(Path(__file__).resolve().parents[2] / "log" / "ros"))
os.environ.update(dds_environment(os.environ))  # before any participant of this process exists

HERE = Path(__file__).parent


def ros_run_path(package: str, executable: str) -> Path:
    """Where ``ros2 run PACKAGE EXECUTABLE`` finds the executable: ``<prefix>/lib/<package>/<executable>``."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(package)) / "lib" / package / executable


@pytest.fixture
def processes() -> Iterator[Callable[..., subprocess.Popen[bytes]]]:
    """Start processes; at the end each gets SIGINT, then SIGKILL after 15 s, so none outlives the test."""
    started: list[subprocess.Popen[bytes]] = []

    def start(*argv: str | Path) -> subprocess.Popen[bytes]:
        proc = subprocess.Popen([str(a) for a in argv], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        stop(proc)


def stop(proc: subprocess.Popen[bytes], timeout: float = 15.0) -> int:
    """SIGINT, then SIGKILL after ``timeout`` [s] (a stopping node hands over what it published for at most
    10 s: hydro_bringup.spinning.FLUSH_TIMEOUT_S)."""
    if proc.poll() is None:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait()
    return proc.returncode


def python_script(name: str) -> list[str]:
    return [sys.executable, str(HERE / name)]


def wait_until(predicate: Callable[[], bool], timeout: float, spin: Callable[[], None]) -> bool:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        spin()
        if predicate():
            return True
    return predicate()


@pytest.fixture(scope="module")
def rclpy_session() -> Iterator[None]:
    """An rclpy context for one test module (modules that manage their own context run between them)."""
    import rclpy

    rclpy.init()
    yield
    shutdown_rclpy()


def shutdown_rclpy(context: Any = None) -> None:
    """Shut ``context`` down (the default one when None) after destroying what this module keeps in it
    (:func:`call_service`'s caller): nothing rclpy is left to the garbage collector (tests/rclpy_guard.py)."""
    import rclpy
    from rclpy.utilities import get_default_context

    default = context is None or context is get_default_context()
    context = get_default_context() if default else context
    if _CALLER.get("context") is context:
        release_caller()
    rclpy.shutdown(context=None if default else context)  # None: a fresh default context for rclpy.init()


def release_caller() -> None:
    """Destroy :func:`call_service`'s caller node and its executor (the next call makes them again)."""
    if _CALLER:
        _CALLER["executor"].shutdown()
        _CALLER["caller"].destroy_node()
        _CALLER.clear()


def release(*nodes: Any) -> None:
    """Destroy ``nodes`` (a test's probes) and the service caller, so that this process has no DDS
    participant left when the graph they watched stops (docs/conventions.md, "Probes go before the graph
    they watch")."""
    for node in nodes:
        node.destroy_node()
    release_caller()


@contextlib.contextmanager
def observed(graph: Graph, *closers: Callable[[], None]) -> Iterator[Graph]:
    """Start ``graph``; when the block ends, close its in-process observers first, then stop it.

    Each of ``closers`` destroys the nodes of one observer (a probe); the service caller goes with them:
    with no node left the process has no DDS participant to hear the graph's writers leave, which Fast DDS
    2.14 can deadlock on (docs/conventions.md, "Probes go before the graph they watch"). A graph stopped
    while a node of this process is alive fails its test (:func:`_probes_go_first`).
    """
    graph.start()
    try:
        yield graph
    finally:
        try:
            for close in closers:
                close()
            release_caller()
        finally:
            graph.stop()


@pytest.fixture(scope="session", autouse=True)
def _probes_go_first() -> Iterator[None]:
    """Fail the test that stops a graph while a node of this process is alive (it is stopped all the same)."""
    original = Graph.stop

    def stop(self: Graph, *args: Any, **kwargs: Any) -> dict[str, int]:
        alive = live_nodes()
        codes = original(self, *args, **kwargs)
        if alive:
            raise AssertionError(
                f"a graph was stopped while node(s) {alive} of the test process were alive: close the probes "
                "first (tests/ros/conftest.py: observed; docs/conventions.md, \"Probes go before the graph "
                "they watch\")"
            )
        return codes

    Graph.stop = stop  # type: ignore[method-assign]
    yield
    Graph.stop = original  # type: ignore[method-assign]


@pytest.fixture
def node(rclpy_session: None) -> Iterator[object]:
    from rclpy.node import Node

    n = Node(f"test_probe_{os.getpid()}")
    yield n
    n.destroy_node()


def spin_for(node: object, seconds: float) -> None:
    import rclpy

    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.02)  # type: ignore[arg-type]


#: Wall-clock deadline for an event a test waits for (a process started, a message heard, a state reported):
#: generous, because a loaded two-core machine runs everything slowly (a node's start took over 20 s in a
#: fresh-clone CI run beside other jobs); only a broken graph reaches it.
DEADLINE_S = 120.0

_CALLERS = itertools.count()
#: How long one service request is given to be answered before it is sent again [s].
SERVICE_ATTEMPT_S = 5.0


def call_service(node: Any, service_type: Any, name: str, request: Any, timeout: float = 60.0) -> Any:
    """Call service ``name`` in ``node``'s context and return the response (asserting it is offered and
    answers).

    The call goes out from one long-lived caller node per context, spun by an executor of its own: spinning
    a probe that records the chain while it calls lost every response to a second client (5 of 5 requests
    in 60 s, the server logging each request), and so did a new caller node per call once a dozen had come
    and gone next to such a probe (measured: every call lost from the 13th on; none with one caller node).
    ``wait_for_service`` says the server is discovered, not that it has matched this client's response
    reader (Fast DDS drops a response whose reader it has not matched within 100 ms, rmw_fastrtps #390 and
    #467), so a request unanswered after :data:`SERVICE_ATTEMPT_S` × attempts is withdrawn and sent again
    until ``timeout``: the services called this way must be idempotent (parameter services, queries).
    """
    caller, executor = _caller(node.context)
    client = caller.create_client(service_type, name)
    try:
        deadline = time.monotonic() + timeout
        assert client.wait_for_service(timeout_sec=timeout), f"no service {name}"
        attempts = 0
        while time.monotonic() < deadline:
            attempts += 1
            future = client.call_async(request)
            left = min(SERVICE_ATTEMPT_S * attempts, deadline - time.monotonic())
            executor.spin_until_future_complete(future, timeout_sec=max(0.0, left))
            if future.done():
                return future.result()
            client.remove_pending_request(future)
        raise AssertionError(f"{name} did not answer {attempts} request(s) in {timeout} s")
    finally:
        caller.destroy_client(client)


_CALLER: dict[str, Any] = {}


def _caller(context: Any) -> tuple[Any, Any]:
    """The service-calling node of ``context`` and its executor (made on first use, kept while the context
    lives: :func:`shutdown_rclpy` destroys them)."""
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.node import Node

    if _CALLER.get("context") is not context or not context.ok():
        assert not _CALLER or not _CALLER["context"].ok(), "shut the other context down with shutdown_rclpy()"
        caller = Node(f"service_caller_{os.getpid()}_{next(_CALLERS)}", context=context)
        executor = SingleThreadedExecutor(context=context)
        executor.add_node(caller)
        keep_for_context(caller)  # outlives the test: destroyed by shutdown_rclpy() before its context goes
        keep_for_context(executor)
        _CALLER.update(context=context, caller=caller, executor=executor)
    return _CALLER["caller"], _CALLER["executor"]


def wait_matched(endpoint: Any, count: int, timeout: float, spin: Callable[[], None]) -> None:
    """Wait until a publisher has matched ``count`` subscriptions (a subscription: publishers): then what it
    publishes reaches them — reliable writers re-send to every reader matched before the sample."""
    counter = getattr(endpoint, "get_subscription_count", None) or endpoint.get_publisher_count
    assert wait_until(lambda: counter() >= count, timeout, spin), (
        f"{endpoint.topic_name}: {counter()} of {count} matched after {timeout} s"
    )


def probe_qos():  # type: ignore[no-untyped-def]
    """QoS of a test's recording subscriptions: reliable with a deep reader cache, so a test process that
    spins slower than the graph publishes loses nothing (the chain's depth 10 would drop the oldest), and
    transient-local: however late the probe's discovery of a writer finishes, it is handed the writer's
    history (the chain's writers keep 10 000 samples) — a volatile probe missed the first 1 000–1 500
    samples of a chain that started before it was matched."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    return QoSProfile(
        depth=100_000, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL
    )


class Spinner:
    """Spins ``node`` on an executor of its own in a background thread, from :meth:`start` to :meth:`stop`,
    so that its readers are taken continuously whatever the test's thread does (an in-process run, a wait
    for a process to end). Callbacks then run on that thread: they should only store what they receive.

    Create or destroy the node's subscriptions only inside ``with spinner.paused():`` — rclpy is not
    thread-safe there: a subscription destroyed while the thread built its wait set killed the thread
    (``InvalidHandle: cannot use Destroyable because destruction was requested``), and the probe heard
    nothing more (the chain test's "still closing the loop" failed, 1 run in 3 of the suite).
    """

    def __init__(self, node: Any, events: bool = False) -> None:
        from rclpy.executors import SingleThreadedExecutor
        from rclpy.experimental import EventsExecutor

        self.node = node
        self._executor = (
            EventsExecutor(context=node.context) if events else SingleThreadedExecutor(context=node.context)
        )
        self._executor.add_node(node)
        self._stopping = threading.Event()
        self._lock = threading.Lock()
        self.dropped_events = 0  #: events of destroyed endpoints the executor handed over (see _run)
        self._thread = threading.Thread(target=self._run, name=f"spin {node.get_name()}", daemon=True)

    def _run(self) -> None:
        from rclpy.impl.implementation_singleton import rclpy_implementation as _rclpy

        while not self._stopping.is_set():
            with self._lock:
                try:
                    self._executor.spin_once(timeout_sec=0.05)
                except _rclpy.InvalidHandle:  # an event queued for an endpoint destroyed meanwhile: that one
                    self.dropped_events += 1  # event is lost, not the thread (hydro_bringup.fault_probe)

    def paused(self) -> threading.Lock:
        """``with spinner.paused():`` — the node is not spun meanwhile (waits for at most one 50 ms spin)."""
        return self._lock

    def start(self) -> Spinner:
        self._thread.start()
        return self

    def stop(self) -> None:
        self._stopping.set()
        self._thread.join(timeout=10.0)
        self._executor.remove_node(self.node)
        self._executor.shutdown()

    @staticmethod
    def wait() -> None:
        """What a test passes as ``spin`` to :func:`wait_until` while a :class:`Spinner` runs."""
        time.sleep(0.01)
