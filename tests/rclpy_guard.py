"""Fail a test that leaves an rclpy node, executor or context to the garbage collector.

An rclpy object nobody destroyed is finalized by whichever garbage collection finds it unreachable, in
whatever code that collection interrupts, holding the GIL: a node's parameter services were finalized that
way inside rosbags' YAML parser, and Fast DDS's reader destructor waited forever for its event thread
(docs/conventions.md, "rclpy objects"). So every test destroys what it made, in order: nodes and executors
before their context shuts down, the context last.

The guard wraps the constructors and destructors of ``rclpy.node.Node``, the executors and
``rclpy.Context`` in the test process and keeps a weak reference to each object made. It reports:

- an object made during a test (setup, call or teardown) still undestroyed when the test ends — unless
  it was made by a fixture of a wider scope, or is kept for its context (:func:`keep_for_context`);
- a node or executor still undestroyed when its context shuts down;
- an object the garbage collector freed before anybody destroyed it.

Each finding fails the test it happened in (at teardown), and an object still alive is destroyed then, so
that no collection ever finalizes it. Findings outside any test fail the session.
"""

from __future__ import annotations

import contextlib
import functools
import itertools
import weakref
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

import pytest


@dataclass
class Record:
    """One rclpy object the tests made."""

    kind: str  # "node", "executor", "context"
    name: str
    test: str  # the test (and phase) it was made in
    ref: weakref.ref[Any]
    context: weakref.ref[Any] | None = None
    scoped: bool = False  # made by a fixture wider than a test: checked at its context's shutdown
    kept: bool = False  # kept for its context: destroyed just before the context shuts down
    destroyed: bool = False
    seq: int = field(default_factory=itertools.count().__next__)


_records: dict[int, Record] = {}
_by_id: dict[int, Record] = {}
_findings: list[str] = []
_state: dict[str, Any] = {"test": "(no test)", "wide_fixtures": 0}
_installed: list[bool] = []


def findings() -> list[str]:
    """The findings so far (taken and cleared by the per-test check)."""
    return _findings


def live_nodes() -> list[str]:
    """Name the nodes made so far and not yet destroyed (a live node keeps its context's DDS participant)."""
    records = list(_records.values())
    return [r.name for r in records if r.kind == "node" and not r.destroyed and r.ref() is not None]


def _gone(record: Record, _ref: weakref.ref[Any]) -> None:
    if not record.destroyed:
        _findings.append(
            f"{record.kind} {record.name!r} (made in {record.test}) was finalized without being "
            "destroyed (freed by a garbage collection or its last reference)"
        )
    _records.pop(record.seq, None)
    for key, value in list(_by_id.items()):
        if value is record:
            del _by_id[key]


def _register(obj: Any, kind: str, name: str, context: Any = None) -> None:
    record = Record(kind=kind, name=name, test=_state["test"], ref=None)  # type: ignore[arg-type]
    record.ref = weakref.ref(obj, functools.partial(_gone, record))
    record.context = weakref.ref(context) if context is not None else None
    record.scoped = _state["wide_fixtures"] > 0
    _records[record.seq] = record
    _by_id[id(obj)] = record  # a side table: the C++ EventsExecutor takes no attributes


def _record_of(obj: Any) -> Record | None:
    record = _by_id.get(id(obj))
    return record if record is not None and record.ref() is obj else None


def _mark_destroyed(obj: Any) -> None:
    record = _record_of(obj)
    if record is not None:
        record.destroyed = True


def keep_for_context(obj: Any) -> None:
    """Let ``obj`` (a node or executor) outlive the test that made it: it is destroyed explicitly, in the
    order kept (executors first), just before its context shuts down."""
    record = _record_of(obj)
    if record is not None:
        record.kept = True


def _destroy(obj: Any, kind: str) -> None:
    with contextlib.suppress(Exception):
        if kind == "node":
            obj.destroy_node()
        elif kind == "executor":
            obj.shutdown(timeout_sec=1.0) if not _is_events_executor(obj) else obj.shutdown()
        elif kind == "context":
            obj.try_shutdown()


def _is_events_executor(obj: Any) -> bool:
    return type(obj).__name__ == "EventsExecutor"


def _before_context_shutdown(context: Any) -> None:
    """Destroy what is kept for ``context`` (executors, then nodes); report what else is still alive."""
    of_context = [
        r for r in list(_records.values())
        if not r.destroyed and r.kind != "context" and r.context is not None and r.context() is context
    ]
    for record in sorted(of_context, key=lambda r: (r.kind != "executor", -r.seq)):
        obj = record.ref()
        if obj is None:
            continue
        if not record.kept:
            _findings.append(
                f"{record.kind} {record.name!r} (made in {record.test}) was still alive when its context "
                "shut down"
            )
        _destroy(obj, record.kind)


def install() -> None:
    """Wrap rclpy's constructors and destructors (once; nothing when rclpy cannot be imported)."""
    if _installed:
        return
    _installed.append(True)
    try:
        import rclpy
        import rclpy.executors
        import rclpy.experimental
        import rclpy.experimental.events_executor
        import rclpy.node
    except ImportError:  # the workspace is not sourced: no test of this process can make an rclpy object
        return

    node_init = rclpy.node.Node.__init__
    node_destroy = rclpy.node.Node.destroy_node

    @functools.wraps(node_init)
    def init_node(self: Any, node_name: str, *args: Any, **kwargs: Any) -> None:
        node_init(self, node_name, *args, **kwargs)
        _register(self, "node", self.get_fully_qualified_name(), self.context)

    @functools.wraps(node_destroy)
    def destroy_node(self: Any) -> Any:
        try:
            return node_destroy(self)
        finally:
            _mark_destroyed(self)

    rclpy.node.Node.__init__ = init_node  # type: ignore[method-assign]
    rclpy.node.Node.destroy_node = destroy_node  # type: ignore[method-assign]

    executor_init = rclpy.executors.Executor.__init__
    executor_shutdown = rclpy.executors.Executor.shutdown

    @functools.wraps(executor_init)
    def init_executor(self: Any, *args: Any, **kwargs: Any) -> None:
        executor_init(self, *args, **kwargs)
        _register(self, "executor", type(self).__name__, self.context)

    @functools.wraps(executor_shutdown)
    def shutdown_executor(self: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return executor_shutdown(self, *args, **kwargs)
        finally:
            _mark_destroyed(self)

    rclpy.executors.Executor.__init__ = init_executor  # type: ignore[method-assign]
    rclpy.executors.Executor.shutdown = shutdown_executor  # type: ignore[method-assign]

    global_executor = rclpy.get_global_executor

    @functools.wraps(global_executor)
    def get_global_executor() -> Any:
        executor = global_executor()  # rclpy shuts it down with the default context
        keep_for_context(executor)
        return executor

    rclpy.get_global_executor = get_global_executor

    events_factory = rclpy.experimental.events_executor.EventsExecutor

    @functools.wraps(events_factory)
    def events_executor(*, context: Any = None) -> Any:
        executor = events_factory(context=context)
        _wrap_events_shutdown(type(executor))
        _register(executor, "executor", "EventsExecutor", context or rclpy.utilities.get_default_context())
        return executor

    rclpy.experimental.events_executor.EventsExecutor = events_executor  # type: ignore[assignment]
    rclpy.experimental.EventsExecutor = events_executor  # type: ignore[assignment]

    context_init = rclpy.context.Context.init
    context_shutdown = rclpy.context.Context.shutdown
    context_try_shutdown = rclpy.context.Context.try_shutdown

    @functools.wraps(context_init)
    def init_context(self: Any, *args: Any, **kwargs: Any) -> None:
        context_init(self, *args, **kwargs)
        _register(self, "context", f"domain {self.get_domain_id()}")

    def _shutting(self: Any) -> None:
        _before_context_shutdown(self)
        _mark_destroyed(self)

    @functools.wraps(context_shutdown)
    def shutdown_context(self: Any) -> None:
        _shutting(self)
        context_shutdown(self)

    @functools.wraps(context_try_shutdown)
    def try_shutdown_context(self: Any) -> None:
        if self.ok():
            _shutting(self)
        context_try_shutdown(self)

    rclpy.context.Context.init = init_context  # type: ignore[method-assign]
    rclpy.context.Context.shutdown = shutdown_context  # type: ignore[method-assign]
    rclpy.context.Context.try_shutdown = try_shutdown_context  # type: ignore[method-assign]


def _wrap_events_shutdown(cls: Any) -> None:
    """Mark an EventsExecutor (a C++ class) destroyed when shut down (its class wrapped once)."""
    if getattr(cls, "_rclpy_guard_wrapped", False):
        return
    events_shutdown = cls.shutdown

    def shutdown(self: Any, *args: Any, **kwargs: Any) -> Any:
        try:
            return events_shutdown(self, *args, **kwargs)
        finally:
            _mark_destroyed(self)

    cls.shutdown = shutdown
    cls._rclpy_guard_wrapped = True


def check(test: str) -> list[str]:
    """What ``test`` left behind: its findings, and every object it made that is still undestroyed (each
    destroyed now, so that no garbage collection finalizes it)."""
    left = [
        r for r in list(_records.values())
        if not r.destroyed and not r.scoped and not r.kept and r.test == test
    ]
    found = list(_findings)
    _findings.clear()
    for record in sorted(left, key=lambda r: ({"executor": 0, "node": 1, "context": 2}[r.kind], -r.seq)):
        obj = record.ref()
        if obj is None:
            continue
        found.append(f"{record.kind} {record.name!r} (made in {record.test}) was left undestroyed")
        if record.kind == "context":
            _before_context_shutdown(obj)
        _destroy(obj, record.kind)
        record.destroyed = True
    found.extend(_findings)  # what destroying the leftovers' contexts found
    _findings.clear()
    return found


@contextlib.contextmanager
def in_test(name: str) -> Iterator[None]:
    """Attribute the rclpy objects made meanwhile to ``name``."""
    previous = _state["test"]
    _state["test"] = name
    try:
        yield
    finally:
        _state["test"] = previous


# -- the pytest plugin ---------------------------------------------------------------------------------


def pytest_configure(config: pytest.Config) -> None:
    install()


@pytest.hookimpl(wrapper=True)
def pytest_fixture_setup(fixturedef: pytest.FixtureDef[Any], request: pytest.FixtureRequest) -> Any:
    if fixturedef.scope == "function":
        return (yield)
    _state["wide_fixtures"] += 1
    try:
        return (yield)
    finally:
        _state["wide_fixtures"] -= 1


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Any:
    with in_test(item.nodeid):
        return (yield)


@pytest.hookimpl(wrapper=True)
def pytest_runtest_makereport(item: pytest.Item, call: pytest.CallInfo[None]) -> Any:
    """Fail the test (its teardown, once every fixture it ended is torn down) that left an rclpy object
    to the garbage collector."""
    report = yield
    if call.when == "teardown":
        found = check(item.nodeid)
        if found and report.outcome != "failed":
            report.outcome = "failed"
            report.longrepr = "rclpy objects left to the garbage collector:\n  " + "\n  ".join(found)
    return report


def pytest_sessionfinish(session: pytest.Session, exitstatus: int) -> None:
    left = [r for r in _records.values() if not r.destroyed and r.ref() is not None]
    found = list(_findings) + [
        f"{r.kind} {r.name!r} (made in {r.test}) was still undestroyed at the end of the session"
        for r in left
    ]
    if found:
        reporter = session.config.pluginmanager.get_plugin("terminalreporter")
        if reporter is not None:
            text = "rclpy objects left to the garbage collector:\n  " + "\n  ".join(found)
            reporter.write_line(text, red=True)
        session.exitstatus = pytest.ExitCode.TESTS_FAILED
