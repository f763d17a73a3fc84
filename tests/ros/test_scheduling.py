"""``realtime_priority``: a node's every thread runs SCHED_FIFO once started, or it says why not; a value
out of range is refused at start with the reason."""

from __future__ import annotations

import os
import resource
import select
import subprocess
import time
from collections.abc import Callable

import pytest
from conftest import ros_run_path, stop

pytestmark = pytest.mark.ros
PRIORITY = 15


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


MIDDLEWARE = 25  #: above the chain's priority, as the graph runner gives it (hydro.graph.compose)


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
    """The recorder, the task (chain 0) and the chain's nodes (chain > 0) keep their announcements and
    acknowledgements going while a FIFO chain takes every CPU: their dds.* threads at middleware_priority."""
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
