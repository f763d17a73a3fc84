"""``realtime_priority``: a node's every thread runs SCHED_FIFO once started, or it says why not; a value
out of range is refused at start with the reason."""

from __future__ import annotations

import os
import resource
import select
import subprocess
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from conftest import ros_run_path, stop

pytestmark = pytest.mark.ros
PRIORITY = 15
ROOT = Path(__file__).resolve().parents[2]


def _wait_for_line(proc: subprocess.Popen[bytes], needles: tuple[str, ...], timeout: float) -> str:
    """The first output line holding one of ``needles`` (AssertionError with the output after ``timeout``).

    Reads the pipe's bytes directly: a buffered ``readline`` after ``select`` leaves a second line that came
    in the same chunk in Python's buffer, where ``select`` no longer sees it (the FIFO node's two lines)."""
    assert proc.stdout is not None
    fd = proc.stdout.fileno()
    pending, seen = b"", []
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and proc.poll() is None:
        ready, _, _ = select.select([fd], [], [], 0.2)
        if not ready:
            continue
        chunk = os.read(fd, 65536)
        if not chunk:
            break
        pending += chunk
        *lines, pending = pending.split(b"\n")
        for raw in lines:
            line = raw.decode(errors="replace")
            seen.append(line)
            if any(n in line for n in needles):
                return line
    raise AssertionError(f"none of {needles} within {timeout} s; output:\n{chr(10).join(seen)}")


def _may_use_fifo(priority: int) -> bool:
    return os.geteuid() == 0 or resource.getrlimit(resource.RLIMIT_RTPRIO)[1] >= priority


def test_every_thread_of_a_node_runs_sched_fifo_at_its_realtime_priority(
    processes: Callable[..., subprocess.Popen[bytes]],
) -> None:
    task = processes(
        ros_run_path("hydro_control", "task"), "--ros-args", "-p", f"realtime_priority:={PRIORITY}"
    )
    line = _wait_for_line(task, ("SCHED_FIFO priority", "refused"), timeout=60.0)
    threads = [int(t) for t in os.listdir(f"/proc/{task.pid}/task")]
    policies = {(os.sched_getscheduler(t), os.sched_getparam(t).sched_priority) for t in threads}
    if _may_use_fifo(PRIORITY):
        assert f"SCHED_FIFO priority {PRIORITY} on" in line
        assert len(threads) > 1 and policies == {(os.SCHED_FIFO, PRIORITY)}  # the middleware's threads too
    else:  # refused by the kernel: said so, and the node runs on with the normal scheduler
        assert "refused" in line and policies == {(os.SCHED_OTHER, 0)}
    time.sleep(1.0)  # spinning (rclpy 7.1 may abort on a Ctrl-C in the first moments of the spin)
    assert task.poll() is None
    assert stop(task) == 0  # a clean exit from real-time scheduling


def test_a_realtime_priority_out_of_range_is_refused_at_start_with_the_reason() -> None:
    proc = subprocess.run(
        [str(ros_run_path("hydro_control", "task")), "--ros-args", "-p", "realtime_priority:=120"],
        capture_output=True, timeout=60, text=True,
    )  # fmt: skip
    assert proc.returncode == 2
    assert "refusing to start: realtime_priority" in proc.stdout + proc.stderr


MIDDLEWARE = 25  #: the chain's nodes' as the graph runner gives it (hydro.graph.compose)


def _schedules(pid: int) -> dict[str, set[tuple[int, int]]]:
    """The (policy, priority) pairs of the middleware's threads (Fast DDS: ``dds.*``) and of the others."""
    found: dict[str, set[tuple[int, int]]] = {"middleware": set(), "other": set()}
    for tid in (int(t) for t in os.listdir(f"/proc/{pid}/task")):
        try:
            with open(f"/proc/{pid}/task/{tid}/comm", encoding="utf-8") as comm:
                kind = "middleware" if comm.read().startswith("dds.") else "other"
            found[kind].add((os.sched_getscheduler(tid), os.sched_getparam(tid).sched_priority))
        except (FileNotFoundError, ProcessLookupError):  # a thread that ended meanwhile
            continue
    return found


@pytest.mark.parametrize("chain", [0, PRIORITY], ids=["normal_process", "fifo_process"])
def test_the_middleware_threads_run_above_the_process_at_middleware_priority(
    processes: Callable[..., subprocess.Popen[bytes]], chain: int
) -> None:
    """A node at normal scheduling (chain 0) and at FIFO (chain > 0) keeps its announcements and
    acknowledgements going while a FIFO chain takes every CPU: its dds.* threads at middleware_priority
    (the graph runner's values: the test below and hydro.graph.compose.off_chain_middleware_priority)."""
    node = processes(
        ros_run_path("hydro_control", "task"), "--ros-args",
        "-p", f"realtime_priority:={chain}", "-p", f"middleware_priority:={MIDDLEWARE}",
    )  # fmt: skip
    line = _wait_for_line(node, ("middleware threads at SCHED_FIFO", "refused"), timeout=60.0)
    found = _schedules(node.pid)
    rest = (os.SCHED_FIFO, chain) if chain else (os.SCHED_OTHER, 0)
    if _may_use_fifo(MIDDLEWARE):
        assert f"at SCHED_FIFO {MIDDLEWARE}" in line, line
        assert found["middleware"] == {(os.SCHED_FIFO, MIDDLEWARE)}, found
        assert found["other"] == {rest}, found
    else:  # refused by the kernel: said so, and every thread runs on with the normal scheduler
        assert "refused" in line and found["middleware"] | found["other"] == {(os.SCHED_OTHER, 0)}, found
    stop(node)  # (its clean exit from FIFO: the test above)


def _off_chain_node(name: str, tmp_path: Path) -> Any:
    """The NodeSpec of ``name`` as the graph runner composes it for the benchmark in realtime (the recorder
    and task of a hydro_sim graph, the watch of an external driver's)."""
    from hydro.graph.run import external_graph_nodes, graph_nodes

    benchmark = ROOT / "scenarios" / "benchmark.yaml"
    if name == "driver_watch":
        _recorder, nodes = external_graph_nodes(
            benchmark, "realtime", tmp_path / "bag", None, None, 600.0, tmp_path / "report.json"
        )
    else:
        recorder, nodes = graph_nodes(benchmark, "realtime", tmp_path / "bag")
        nodes = [recorder, *nodes]
    return next(n for n in nodes if n.executable == name)


@pytest.mark.parametrize("name", ["recorder", "task", "driver_watch"])
def test_no_thread_of_a_process_off_the_chain_runs_at_or_above_the_chain(name: str, tmp_path: Path) -> None:
    """Issue 23: every recorder's middleware ran at the chain's priority + 5 (SCHED_FIFO 25); in a 10-minute
    healthy realtime run beside other graphs the watchdog tripped 477 times, and the CPU around the longest
    command gap (15.96 s) went to ``recorder/dds.ev.0``. A process off the chain, started with the
    parameters the graph runner gives it, has no thread at a real-time priority at or above the chain's
    (hydro.graph.compose.off_chain_middleware_priority); its middleware still runs above every normal thread,
    so a loaded machine does not drop it from the graph."""
    from hydro.graph.compose import REALTIME_PRIORITY
    from hydro.graph.processes import Graph

    spec = _off_chain_node(name, tmp_path)
    graph = Graph([spec], tmp_path / "logs")
    with graph:
        deadline = time.monotonic() + 120.0
        needles = ("middleware threads at SCHED_FIFO", "refused")
        while not any(n in graph.log_text(spec.name) for n in needles):
            assert time.monotonic() < deadline, f"no scheduling line in 120 s:\n{graph.log_text(spec.name)}"
            assert graph.processes[spec.name].poll() is None, graph.log_text(spec.name)
            time.sleep(0.1)  # polling a log file: no event to wait on
        pid = graph.processes[spec.name].pid
        found = _schedules(pid)
        threads = found["middleware"] | found["other"]
        realtime = {(p, q) for p, q in threads if p in (os.SCHED_FIFO, os.SCHED_RR)}
        assert all(q < REALTIME_PRIORITY for _p, q in realtime), (name, found)
        if _may_use_fifo(REALTIME_PRIORITY):  # above every normal thread: not dropped from a loaded graph
            assert found["middleware"] and all(
                p == os.SCHED_FIFO and q > 0 for p, q in found["middleware"]
            ), (name, found)
