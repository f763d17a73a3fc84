"""Nodes end when their supervisor dies: a killed ``hydro run --graph`` (or test) leaves no orphan behind —
once an orphaned lockstep chain ran flat out at SCHED_FIFO for 15 min after its supervisor was killed."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import time
from pathlib import Path

import pytest
from conftest import python_script

pytestmark = pytest.mark.ros
STARTUP_S = 90.0  #: the nodes load their caches on two shared cores
GONE_S = 30.0  #: a stopping node hands over what it published for at most 10 s (FLUSH_TIMEOUT_S)


def _alive(pid: int) -> bool:
    """Running (a zombie no init has reaped yet counts as gone)."""
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")


def _wait(predicate, timeout: float) -> bool:  # type: ignore[no-untyped-def]
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return True
        time.sleep(0.05)
    return predicate()


def test_nodes_stop_when_their_supervisor_is_killed(tmp_path: Path) -> None:
    supervisor = subprocess.Popen(
        [*python_script("supervisor.py"), str(tmp_path)], stdout=subprocess.PIPE, stderr=subprocess.STDOUT
    )
    pids: dict[str, int] = {}
    try:
        assert supervisor.stdout is not None
        pids = json.loads(supervisor.stdout.readline())
        logs = {name: tmp_path / f"{name}.log" for name in pids}
        # both nodes spinning: each says so when it sets its scheduling, right before it spins
        spinning = ("SCHED_FIFO priority", "refused")
        started = _wait(
            lambda: all(p.exists() and any(w in p.read_text() for w in spinning) for p in logs.values()),
            STARTUP_S,
        )
        assert started, {n: p.read_text() if p.exists() else "" for n, p in logs.items()}
        supervisor.send_signal(signal.SIGKILL)
        supervisor.wait()
        gone = _wait(lambda: not any(_alive(pid) for pid in pids.values()), GONE_S)
        assert gone, {name: _alive(pid) for name, pid in pids.items()}
        for name, path in logs.items():
            assert "the supervisor of this graph is gone: stopping" in path.read_text(), name
    finally:
        for pid in pids.values():
            if _alive(pid):
                os.killpg(pid, signal.SIGKILL)
        if supervisor.poll() is None:
            supervisor.kill()
            supervisor.wait()
