"""End a run whose test is stuck where no Python code can run, with every thread's stack and the test's name.

pytest-timeout (``timeout`` in pyproject.toml) fails a test that overruns its limit while Python runs:
SIGALRM, the stacks of every thread printed, the next test goes on. A test stuck in native code that
holds the GIL (a garbage collection finalizing a Fast DDS reader that waits for its event thread) runs no
signal handler, so a watcher process of its own arms a second limit, :data:`GRACE_S` later, for each
test: when it expires the watcher writes the test's name and every thread's Python and native stack
(``py-spy dump --native``; gdb where py-spy is missing) to the hang report (``HYDRO_HANG_REPORT``, default
``log/hang-report.txt``) and to standard error, then aborts the test process (SIGABRT: faulthandler
prints the Python stacks once more; SIGKILL 10 s later). The run ends there, failed, instead of hanging.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

#: How long after pytest-timeout's limit the watcher gives up on the test [s]: pytest-timeout's own
#: failure (stacks, teardown of the test's processes: each stopped within 15 s) must have its time first.
GRACE_S = float(os.environ.get("HYDRO_HANG_GRACE_S", "90"))
#: Limit of a test when pytest-timeout has none [s].
DEFAULT_LIMIT_S = 900.0

_WATCHER = r'''
import os, select, shutil, signal, subprocess, sys, time
pid, report = int(sys.argv[1]), sys.argv[2]
deadline, test, limit = None, "", 0.0
def write(text):
    sys.stderr.write(text); sys.stderr.flush()
    with open(report, "a") as f:
        f.write(text)
def dump():
    for argv in (["py-spy", "dump", "--native", "--pid", str(pid)],
                 ["gdb", "-p", str(pid), "-batch", "-ex", "thread apply all bt"]):
        beside = os.path.join(os.path.dirname(sys.executable), argv[0])  # the venv's bin/, unsourced too
        exe = shutil.which(argv[0]) or (beside if os.path.exists(beside) else None)
        if exe is None:
            continue
        try:
            out = subprocess.run([exe] + argv[1:], capture_output=True, text=True, timeout=60)
            return f"$ {' '.join(argv)}\n{out.stdout}{out.stderr}"
        except (OSError, subprocess.SubprocessError) as exc:
            return f"$ {' '.join(argv)}: {exc}\n"
    return "(neither py-spy nor gdb found: the Python stacks follow from faulthandler)\n"
pending = b""
while True:
    # the pipe is read unbuffered (a buffered readline after select hid lines already read) and the test
    # process is looked at every second: a child it forked may hold the pipe open after it is gone
    wait = 1.0 if deadline is None else max(0.0, min(1.0, deadline - time.monotonic()))
    ready, _, _ = select.select([sys.stdin], [], [], wait)
    if ready:
        chunk = os.read(sys.stdin.fileno(), 65536)
        if not chunk:
            break  # the test process closed the pipe
        pending += chunk
        *lines, pending = pending.split(b"\n")
        words = lines[-1].decode().split(" ", 2) if lines else [""]
        if words[0] == "quit":
            break
        if words[0] == "arm":  # the newest line decides: an arm, or a disarm
            limit = float(words[1]); deadline, test = time.monotonic() + limit, words[2]
        elif lines:
            deadline = None
        continue
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        break
    if deadline is None or time.monotonic() < deadline:
        continue
    write(f"\nHUNG: {test} did not end within {limit:.0f} s (pid {pid}); every thread's stack:\n")
    write(dump())
    write(f"HUNG: {test}: aborting pid {pid}\n")
    try:
        os.kill(pid, signal.SIGABRT)
        for _ in range(100):  # gone, or a zombie its parent has not reaped yet
            time.sleep(0.1)
            with open(f"/proc/{pid}/stat") as f:
                if f.read().rsplit(")", 1)[1].split()[0] in "ZX":
                    break
        else:
            os.kill(pid, signal.SIGKILL)
    except (ProcessLookupError, FileNotFoundError):
        pass
    break
'''

_watcher: dict[str, Any] = {}


def _report_path(config: pytest.Config) -> Path:
    return Path(os.environ.get("HYDRO_HANG_REPORT") or Path(config.rootpath) / "log" / "hang-report.txt")


def pytest_configure(config: pytest.Config) -> None:
    path = _report_path(config)
    path.parent.mkdir(parents=True, exist_ok=True)
    path.unlink(missing_ok=True)
    proc = subprocess.Popen(
        [sys.executable, "-c", _WATCHER, str(os.getpid()), str(path)],
        stdin=subprocess.PIPE,
        text=True,
        start_new_session=True,  # a Ctrl-C of the run reaches pytest, not its watcher
    )
    _watcher.update(proc=proc, path=path)


def pytest_unconfigure(config: pytest.Config) -> None:
    proc = _watcher.pop("proc", None)
    if proc is not None:
        _send_to(proc, "quit")
        proc.stdin.close()
        try:
            proc.wait(timeout=30)
        except subprocess.TimeoutExpired:
            proc.kill()


def limit_s(item: pytest.Item) -> float:
    """The test's pytest-timeout limit [s] (its ``timeout`` marker, else the ini's; DEFAULT_LIMIT_S for 0)."""
    marker = item.get_closest_marker("timeout")
    value: Any = marker.args[0] if marker is not None and marker.args else item.config.getini("timeout")
    try:
        limit = float(value)
    except (TypeError, ValueError):
        limit = 0.0
    return limit if limit > 0 else DEFAULT_LIMIT_S


def _send(line: str) -> None:
    proc = _watcher.get("proc")
    if proc is not None:
        _send_to(proc, line)


def _send_to(proc: subprocess.Popen[str], line: str) -> None:
    if proc.poll() is None and proc.stdin is not None:
        proc.stdin.write(line + "\n")
        proc.stdin.flush()


@pytest.hookimpl(wrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None) -> Any:
    _send(f"arm {limit_s(item) + GRACE_S:.1f} {item.nodeid}")
    try:
        return (yield)
    finally:
        _send("disarm")
