"""Helpers of the design tests."""

from __future__ import annotations

import os
import signal
import subprocess
from collections.abc import Callable

import pytest


def _stop(proc: subprocess.Popen[bytes]) -> None:
    """SIGINT the process group of ``proc`` (started with ``start_new_session``), SIGKILL after 30 s."""
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(30)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(30)


@pytest.fixture(scope="session")
def stop_process() -> Callable[[subprocess.Popen[bytes]], None]:
    return _stop
