"""Host stalls: the moments a CPU of this machine ran none of its threads, seen from inside the guest.

A realtime chain stall with no node event beside it (:func:`hydro.bench.stall_analysis.attribute`) was "the
middleware or the host". This probe tells the host apart: one process per CPU, pinned there at
SCHED_FIFO :data:`PRIORITY` (above every thread of a graph: chain 20, middleware 25), sleeps
:data:`TICK_S` at a time and records every wake-up more than :data:`GAP_NS` late. Nothing in the guest's
scheduler can hold such a thread off its CPU; what can is the hypervisor not running the virtual CPU
(steal, often unreported by the host) or the guest's kernel (interrupts, real-time throttling). Each gap
carries the CPU's steal over the :data:`STEAL_READ_S` windows around it (``/proc/stat``, 10 ms ticks).

Costs ≈ 20 µs of CPU per wake-up (2 % of a CPU) and holds the CPU for nothing longer. Without the right to
real-time scheduling it runs at normal priority and says so (``fifo: false``): then its gaps are also the
guest's own load.

``python -m hydro.bench.hostprobe CPU OUT`` runs until SIGTERM/SIGINT (or its parent is gone), then writes
OUT (JSON: cpu, fifo, wakes, gaps as [start ns CLOCK_MONOTONIC, gap ns, steal ns]).

A node that waited for a CPU (``cpu_wait``) says that it did not run, not what ran instead. The holders'
sampler (:func:`sample_holders`, ``python -m hydro.bench.hostprobe holders OUT``) says that: every
:data:`HOLDERS_S` it reads the CPU time of every thread of the machine (``/proc/PID/task/TID/schedstat``)
and keeps each one's growth of :data:`HOLDER_MIN_NS` or more; :func:`holders_during` sums them over the
samples around a stall. It runs at normal priority, so it never delays the chain: while real-time
threads hold both CPUs it waits too, and its next sample then covers the whole wait (the kernel runs
normal threads at least 50 ms a second). Costs ≈ 4 ms of CPU per sample (250 threads), 4 % of a CPU.
A thread that exits between two samples takes its last interval with it.
"""

from __future__ import annotations

import gc
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from types import FrameType
from typing import Any

from hydro.base.stalls import StallEvent
from hydro.base.timing import cpu_times

#: SCHED_FIFO priority of the probe (above the graph's chain 20 and middleware 25; below the kernel's 99).
PRIORITY = 90
#: The probe's sleep [s].
TICK_S = 0.001
#: A wake-up later than this is a gap [ns] (the chain's stall analysis records node events from 2 ms).
GAP_NS = 2_000_000
#: How often the probe reads its CPU's steal [s].
STEAL_READ_S = 0.1
#: Ticks per second of ``/proc/stat`` (USER_HZ).
_USER_HZ = os.sysconf("SC_CLK_TCK")
#: The holders' sampler's interval [s] (a 10 ms stall lies within one or two samples).
HOLDERS_S = 0.1
#: CPU time a thread must have gained within a sample to be kept [ns].
HOLDER_MIN_NS = 1_000_000


def cpu_steal_ns(cpu: int) -> int:
    """The steal time of ``cpu`` so far (``/proc/stat``, :func:`hydro.base.timing.cpu_times`) [ns]."""
    return cpu_times(cpu)[0] * 1_000_000_000 // _USER_HZ


def probe(cpu: int, out: Path, parent: int | None = None) -> None:
    """Probe ``cpu`` for late wake-ups until SIGTERM/SIGINT (or ``parent`` is gone), then write ``out``."""
    stop = False

    def _stop(_signum: int, _frame: FrameType | None) -> None:
        nonlocal stop
        stop = True

    for sig in (signal.SIGTERM, signal.SIGINT):  # before pinning: a pinned probe always writes its file
        signal.signal(sig, _stop)
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(PRIORITY))
        fifo = True
    except PermissionError:
        fifo = False
    os.sched_setaffinity(0, {cpu})
    gc.disable()  # nothing here is cyclic; a collection would be the probe's own gap
    mono, sleep, tick = time.monotonic_ns, time.sleep, round(TICK_S * 1e9)
    gaps: list[list[int]] = []
    open_gaps: list[list[int]] = []  # waiting for the steal read after them
    wakes = 0
    prev = mono()
    steal_at, steal = prev, cpu_steal_ns(cpu)
    while not stop:
        sleep(TICK_S)
        now = mono()
        wakes += 1
        late = now - prev - tick
        if late > GAP_NS:
            gap = [prev, late, steal]  # the steal read before it, replaced by the difference below
            gaps.append(gap)
            open_gaps.append(gap)
        prev = now
        if now - steal_at >= STEAL_READ_S * 1e9:
            steal_at, steal = now, cpu_steal_ns(cpu)
            for gap in open_gaps:
                gap[2] = steal - gap[2]
            open_gaps.clear()
            if parent is not None and os.getppid() != parent:
                break
    for gap in open_gaps:
        gap[2] = cpu_steal_ns(cpu) - gap[2]
    part = out.with_name(out.name + ".part")
    part.write_text(json.dumps({"cpu": cpu, "fifo": fifo, "wakes": wakes, "gaps": gaps}))
    os.replace(part, out)


def _thread_times() -> dict[int, tuple[int, int]]:
    """Return tid → (pid, CPU time so far [ns]) of every thread of the machine."""
    times: dict[int, tuple[int, int]] = {}
    for pid_name in os.listdir("/proc"):
        if not pid_name.isdigit():
            continue
        pid = int(pid_name)
        try:
            tids = os.listdir(f"/proc/{pid}/task")
        except OSError:
            continue  # exited meanwhile
        for tid_name in tids:
            try:
                with open(f"/proc/{pid}/task/{tid_name}/schedstat", "rb") as f:
                    times[int(tid_name)] = (pid, int(f.read().split(maxsplit=1)[0]))
            except (OSError, ValueError, IndexError):
                continue
    return times


def _thread_name(pid: int, tid: int) -> str:
    """Return ``process/thread`` as the kernel names them (``comm``: their first 15 characters).

    A Python process is named by what it runs (``python -m hydro.bench.hostprobe`` → ``python:hostprobe``).
    """
    names = []
    for path in (f"/proc/{pid}/comm", f"/proc/{pid}/task/{tid}/comm"):
        try:
            with open(path) as f:
                names.append(f.read().strip())
        except OSError:
            names.append("?")
    if names[0].startswith("python"):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as f:
                args = f.read().decode(errors="replace").split("\0")
        except OSError:
            args = []
        if "-m" in args[:-1]:
            what = args[args.index("-m") + 1].rsplit(".", 1)[-1]  # a module: its last name
        else:
            what = args[1].rsplit("/", 1)[-1] if len(args) > 1 else ""  # a script: its file name
        if what:
            names = [f"python:{what}" if n == names[0] else n for n in names]
    return names[0] if tid == pid else "/".join(names)


def sample_holders(
    out: Path,
    running: Callable[[], bool],
    interval_s: float = HOLDERS_S,
    started: Callable[[], None] | None = None,
) -> None:
    """Sample the CPU time each thread of the machine gained, then write ``out``.

    Every ``interval_s`` while ``running()``, and once more after: the CPU time each thread of the machine
    gained (all of it for a thread started meanwhile), those of :data:`HOLDER_MIN_NS` or more; then writes
    ``out`` (JSON: ``names`` tid → process/thread, ``samples`` [end ns CLOCK_MONOTONIC, start ns,
    {tid: ns}]). ``started`` is called once the first reading is taken.
    """
    names: dict[int, str] = {}
    samples: list[list[object]] = []
    before, at = _thread_times(), time.monotonic_ns()
    if started is not None:
        started()
    while True:
        go_on = running()
        if go_on:
            time.sleep(interval_s)
        now, now_at = _thread_times(), time.monotonic_ns()
        gained = {}
        for tid, (pid, ns) in now.items():
            prev = before.get(tid)
            grew = ns - (prev[1] if prev is not None else 0)
            if grew >= HOLDER_MIN_NS:
                gained[tid] = grew
                if tid not in names:
                    names[tid] = _thread_name(pid, tid)
        samples.append([now_at, at, gained])
        before, at = now, now_at
        if not go_on:
            break
    part = out.with_name(out.name + ".part")
    part.write_text(json.dumps({"interval_s": interval_s, "names": names, "samples": samples}))
    os.replace(part, out)


def _holders_main(out: Path, parent: int | None) -> None:
    """:func:`sample_holders` until SIGTERM/SIGINT or the parent is gone."""
    stop = False

    def _stop(_signum: int, _frame: FrameType | None) -> None:
        nonlocal stop
        stop = True

    for sig in (signal.SIGTERM, signal.SIGINT):
        signal.signal(sig, _stop)
    gc.disable()  # nothing here is cyclic
    sample_holders(out, lambda: not stop and (parent is None or os.getppid() == parent))


def read_holders(path: Path) -> dict[str, Any]:
    """The holders' sampler's file (:func:`sample_holders`), read once for every stall of a run."""
    data: dict[str, Any] = json.loads(path.read_text())
    return data


def holders_during(data: dict[str, Any], start_ns: int, end_ns: int, listed: int = 4) -> str:
    """Return the threads that ran most in the holders' samples overlapping [``start_ns``, ``end_ns``].

    The samples are those of the holders' file (:func:`read_holders`); the threads come as
    ``"the CPUs ran in the 1.2 s around it: driver 610 ms, …"``; "" if no sample overlaps (the sampler was
    not running).
    """
    names = {int(tid): name for tid, name in data["names"].items()}
    total: dict[str, int] = {}
    lo, hi = None, None
    for end, start, gained in data["samples"]:
        if end <= start_ns or start >= end_ns:
            continue
        lo, hi = start if lo is None else min(lo, start), end if hi is None else max(hi, end)
        for tid, ns in gained.items():
            name = names.get(int(tid), f"thread {tid}")
            total[name] = total.get(name, 0) + int(ns)
    if lo is None or hi is None:
        return ""
    top = sorted(total.items(), key=lambda kv: -kv[1])[:listed]
    ran = ", ".join(f"{name} {ns / 1e6:.0f} ms" for name, ns in top) or "no thread over 1 ms"
    return f"the CPUs ran in the {(hi - lo) / 1e9:.2f} s around it: {ran}"


def host_events(files: Sequence[Path]) -> tuple[list[StallEvent], dict[str, object]]:
    """The probes' gaps as stall events (node ``host cpuN``, kind ``host``) and a summary per CPU."""
    events: list[StallEvent] = []
    summary: dict[str, object] = {}
    for path in files:
        data = json.loads(path.read_text())
        cpu, fifo = int(data["cpu"]), bool(data["fifo"])
        gaps = data["gaps"]
        summary[f"cpu{cpu}"] = {
            "fifo": fifo,
            "wakes": int(data["wakes"]),
            "gaps_over_ms": GAP_NS / 1e6,
            "gaps": len(gaps),
            "longest_gap_ms": round(max((g[1] for g in gaps), default=0) / 1e6, 3),
        }
        holder = (
            f"a SCHED_FIFO {PRIORITY} probe pinned to cpu{cpu} woke late: the hypervisor did not run this "
            "virtual CPU, or the guest's kernel held it"
            if fifo
            else f"a probe pinned to cpu{cpu} (normal priority: no real-time scheduling allowed) woke late"
        )
        events += [
            StallEvent(
                f"host cpu{cpu}",
                "host",
                int(start),
                gap / 1e6,
                f"{holder}; steal {steal / 1e6:.0f} ms around it",
            )
            for start, gap, steal in gaps
        ]
    return events, summary


class HostProbes:
    """One probe process per CPU and the holders' sampler while the ``with`` block runs.

    After it, :meth:`events` and :attr:`holders` (the sampler's file, once it exists).
    """

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.files = [folder / f"hostprobe-cpu{cpu}.json" for cpu in sorted(os.sched_getaffinity(0))]
        self.holders_file = folder / "cpu-holders.json"
        self._processes: list[subprocess.Popen[bytes]] = []

    def __enter__(self) -> HostProbes:
        parent = str(os.getpid())
        for what, path in [
            *((p.stem.removeprefix("hostprobe-cpu"), p) for p in self.files),
            ("holders", self.holders_file),
        ]:
            self._processes.append(
                subprocess.Popen([sys.executable, "-m", "hydro.bench.hostprobe", what, str(path), parent])
            )
        return self

    def __exit__(self, *_exc: object) -> None:
        for process in self._processes:
            process.terminate()
        for process in self._processes:
            try:
                process.wait(timeout=10.0)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()

    def events(self) -> tuple[list[StallEvent], dict[str, object]]:
        """Return the probes' gaps as stall events and a summary per CPU (:func:`host_events`)."""
        return host_events([path for path in self.files if path.exists()])

    @property
    def holders(self) -> Path | None:
        """The holders' sampler's file (:func:`holders_during`), None if it wrote none."""
        return self.holders_file if self.holders_file.exists() else None


def main(argv: list[str] | None = None) -> None:
    """Run a probe on one CPU, or the holders' sampler, as the command line asks.

    Usage: ``python -m hydro.bench.hostprobe CPU|holders OUT [PARENT_PID]``.
    """
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (2, 3) or not (args[0].isdigit() or args[0] == "holders"):
        print("usage: python -m hydro.bench.hostprobe CPU|holders OUT [PARENT_PID]", file=sys.stderr)
        raise SystemExit(2)
    parent = int(args[2]) if len(args) == 3 else None
    if args[0] == "holders":
        _holders_main(Path(args[1]), parent)
    else:
        probe(int(args[0]), Path(args[1]), parent)


if __name__ == "__main__":
    main()
