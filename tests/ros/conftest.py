"""Fixtures for tests that run real rclpy processes over DDS on this machine.

Each test session gets its own ROS domain and localhost-only discovery, so concurrent runs on a shared
machine cannot hear each other.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any

import pytest

os.environ["ROS_DOMAIN_ID"] = str(1 + os.getpid() % 100)
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("ROS_LOG_DIR", str(Path(__file__).resolve().parents[2] / "log" / "ros"))

HERE = Path(__file__).parent


def ros_run_path(package: str, executable: str) -> Path:
    """Where ``ros2 run PACKAGE EXECUTABLE`` finds the executable: ``<prefix>/lib/<package>/<executable>``."""
    from ament_index_python.packages import get_package_prefix

    return Path(get_package_prefix(package)) / "lib" / package / executable


@pytest.fixture
def processes() -> Iterator[Callable[..., subprocess.Popen[bytes]]]:
    """Start processes; at the end each gets SIGINT, then SIGKILL after 5 s, so none outlives the test."""
    started: list[subprocess.Popen[bytes]] = []

    def start(*argv: str | Path) -> subprocess.Popen[bytes]:
        proc = subprocess.Popen([str(a) for a in argv], stdout=subprocess.PIPE, stderr=subprocess.STDOUT)
        started.append(proc)
        return proc

    yield start
    for proc in started:
        stop(proc)


def stop(proc: subprocess.Popen[bytes], timeout: float = 5.0) -> int:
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
    rclpy.shutdown()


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


def call_service(node: Any, service_type: Any, name: str, request: Any, timeout: float = 20.0) -> Any:
    """Call service ``name`` from ``node`` and return the response (asserting it is offered and answers)."""
    import rclpy

    client = node.create_client(service_type, name)
    assert client.wait_for_service(timeout_sec=timeout), f"no service {name}"
    future = client.call_async(request)
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    assert future.done(), f"{name} did not answer"
    return future.result()


def probe_qos():  # type: ignore[no-untyped-def]
    """QoS of a test's recording subscriptions: reliable with a deep reader cache, so a test process that
    spins slower than the graph publishes loses nothing (the chain's depth 10 would drop the oldest)."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy

    return QoSProfile(depth=100_000, reliability=ReliabilityPolicy.RELIABLE)
