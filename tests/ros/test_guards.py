"""The test guards catch what they are for: an rclpy node left to the garbage collector fails its test, a
test stuck in native code holding the GIL ends the run with its name and native stack. And the graph's
own teardown path, a subscription destroyed in its callback under traffic, does not hang.

Each guard case runs a small test file in a pytest process of its own, with the guards of this suite
(tests/rclpy_guard.py, tests/hang_guard.py) registered as the suite's own conftest does.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from conftest import DEADLINE_S, python_script

pytestmark = pytest.mark.ros
TESTS = Path(__file__).resolve().parents[1]

CONFTEST = f"""
import sys
sys.path.insert(0, {str(TESTS)!r})
import hang_guard, rclpy_guard

def pytest_configure(config):
    config.pluginmanager.register(rclpy_guard, "hydro-rclpy-guard")
    config.pluginmanager.register(hang_guard, "hydro-hang-guard")
"""

LEAKS = """
import os
import rclpy
from rclpy.node import Node

def test_destroys_what_it_makes():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node("tidy", context=context)
    node.destroy_node()
    rclpy.shutdown(context=context)

def test_leaves_a_node():
    context = rclpy.Context()
    rclpy.init(context=context)
    node = Node("left_behind", context=context)
    rclpy.shutdown(context=context)

def test_drops_a_node():
    context = rclpy.Context()
    rclpy.init(context=context)
    Node("dropped", context=context)  # its last reference gone here: finalized, not destroyed
    rclpy.shutdown(context=context)

KEPT = []

def test_leaves_a_context():
    KEPT.append(rclpy.Context())
    KEPT[-1].init()

def test_after_the_leaks_runs_clean():
    pass
"""

STUCK = """
import ctypes
import pytest

@pytest.mark.timeout(2)
def test_stuck_in_native_code_holding_the_gil():
    libc = ctypes.PyDLL(None)  # PyDLL: the call keeps the GIL, as rclpy's finalizer did inside a collection
    mutex = ctypes.create_string_buffer(64)  # zeroed: PTHREAD_MUTEX_INITIALIZER
    libc.pthread_mutex_lock(mutex)
    libc.pthread_mutex_lock(mutex)  # relocked by its owner: waits forever, deaf to signals

def test_never_reached():
    pass
"""


def _run(tmp_path: Path, body: str, **env: str) -> tuple[subprocess.CompletedProcess[str], Path]:
    (tmp_path / "conftest.py").write_text(CONFTEST)
    (tmp_path / "test_case.py").write_text(body)
    report = tmp_path / "hang-report.txt"
    result = subprocess.run(
        [sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "-rfE", "--rootdir", str(tmp_path),
         str(tmp_path / "test_case.py")],
        capture_output=True,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "HYDRO_HANG_REPORT": str(report), **env},
        timeout=DEADLINE_S,
    )
    return result, report


def test_a_node_or_context_left_undestroyed_fails_its_own_test_and_no_other(tmp_path: Path) -> None:
    result, _ = _run(tmp_path, LEAKS)
    out = result.stdout + result.stderr
    assert result.returncode == 1, out
    assert re.search(r"^5 passed, .*3 errors", out, re.MULTILINE), out  # errors at teardown: the calls passed
    for leak in ("test_leaves_a_node", "test_drops_a_node", "test_leaves_a_context"):
        assert f"ERROR test_case.py::{leak}" in out, out
    made = "(made in test_case.py::"
    assert f"node '/left_behind' {made}test_leaves_a_node) was still alive when its context" in out, out
    assert f"node '/dropped' {made}test_drops_a_node) was finalized without being destroyed" in out, out
    assert re.search(r"context .domain \d+. \(made in test_case.py::test_leaves_a_context\) was left", out)
    for clean in ("test_destroys_what_it_makes", "test_after_the_leaks_runs_clean"):
        assert f"ERROR test_case.py::{clean}" not in out, out


def test_a_test_stuck_in_native_code_ends_the_run_with_its_name_and_native_stack(tmp_path: Path) -> None:
    result, report = _run(tmp_path, STUCK, HYDRO_HANG_GRACE_S="2")
    out = result.stdout + result.stderr
    assert result.returncode != 0, out
    text = report.read_text()
    hung = "HUNG: test_case.py::test_stuck_in_native_code_holding_the_gil did not end within 4 s"
    assert hung in text, text
    assert "pthread_mutex_lock" in text, text  # the native frame it is stuck in (py-spy --native)
    assert "test_stuck_in_native_code_holding_the_gil (test_case.py" in text, text  # and its Python frame
    assert "test_never_reached" not in out.replace("def test_never_reached", ""), out


#: Subscribe-take-destroy cycles of the resubscriber: every graph start drops one or two subscriptions
#: this way, so 300 cycles are 150 graph starts' worth of that teardown, under traffic.
RESUBSCRIBE_CYCLES = 300


def test_a_subscription_destroyed_in_its_callback_under_traffic_never_hangs(node, processes) -> None:  # type: ignore[no-untyped-def]
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    topic = f"resubscribe_{os.getpid()}"
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.VOLATILE)
    publisher = node.create_publisher(Float64MultiArray, topic, qos)
    proc = processes(*python_script("resubscriber.py"), topic, str(RESUBSCRIBE_CYCLES))
    lines: list[str] = []
    reader = threading.Thread(
        target=lambda: lines.extend(line.decode().rstrip() for line in proc.stdout), daemon=True  # type: ignore[union-attr]
    )
    reader.start()
    msg = Float64MultiArray(data=[0.0, 0.0, 0.0])
    deadline = time.monotonic() + 4 * DEADLINE_S
    last_progress, heard = time.monotonic(), 0
    while proc.poll() is None and time.monotonic() < deadline:
        publisher.publish(msg)  # ~1 kHz, the chain's pace at T = 1 ms
        time.sleep(0.001)
        if len(lines) != heard:
            last_progress, heard = time.monotonic(), len(lines)
        if time.monotonic() - last_progress > DEADLINE_S:
            break  # no progress line for a whole deadline: stuck
    stacks = ""
    if proc.poll() is None:
        spy = shutil.which("py-spy") or str(Path(sys.executable).with_name("py-spy"))
        argv = [spy, "dump", "--native", "--pid", str(proc.pid)]
        dump = subprocess.run(argv, capture_output=True, text=True)
        stacks = dump.stdout + dump.stderr
    else:
        reader.join(timeout=DEADLINE_S)  # its last lines
    node.destroy_publisher(publisher)
    assert f"done {RESUBSCRIBE_CYCLES}" in lines, f"stuck after {lines[-1:] or 'no cycle'}:\n{stacks}"
