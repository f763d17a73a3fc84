"""Host stalls: the moments a CPU of this machine ran none of its threads, seen from inside the guest.

A realtime chain stall with no node event beside it (:func:`hydro.graph.stalls.attribute`) was "the
middleware or the host". This probe tells the host apart: one process per CPU, pinned there at
SCHED_FIFO :data:`PRIORITY` (above every thread of a graph: chain 20, middleware 25), sleeps
:data:`TICK_S` at a time and records every wake-up more than :data:`GAP_NS` late. Nothing in the guest's
scheduler can hold such a thread off its CPU; what can is the hypervisor not running the virtual CPU
(steal, often unreported by the host) or the guest's kernel (interrupts, real-time throttling). Each gap
carries the CPU's steal over the :data:`STEAL_READ_S` windows around it (``/proc/stat``, 10 ms ticks).

Costs ≈ 20 µs of CPU per wake-up (2 % of a CPU) and holds the CPU for nothing longer. Without the right to
real-time scheduling it runs at normal priority and says so (``fifo: false``): then its gaps are also the
guest's own load.

``python -m hydro.graph.hostprobe CPU OUT`` runs until SIGTERM/SIGINT (or its parent is gone), then writes
OUT (JSON: cpu, fifo, wakes, gaps as [start ns CLOCK_MONOTONIC, gap ns, steal ns]).
"""

from __future__ import annotations

import gc
import json
import os
import signal
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from types import FrameType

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


def cpu_steal_ns(cpu: int) -> int:
    """The steal time of ``cpu`` so far (``/proc/stat``, :func:`hydro.base.timing.cpu_times`) [ns]."""
    return cpu_times(cpu)[0] * 1_000_000_000 // _USER_HZ


def probe(cpu: int, out: Path, parent: int | None = None) -> None:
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
    """One probe process per CPU while the ``with`` block runs; :meth:`events` after it."""

    def __init__(self, folder: Path) -> None:
        self.folder = folder
        self.files = [folder / f"hostprobe-cpu{cpu}.json" for cpu in sorted(os.sched_getaffinity(0))]
        self._processes: list[subprocess.Popen[bytes]] = []

    def __enter__(self) -> HostProbes:
        for path in self.files:
            cpu = path.stem.removeprefix("hostprobe-cpu")
            self._processes.append(
                subprocess.Popen(
                    [sys.executable, "-m", "hydro.graph.hostprobe", cpu, str(path), str(os.getpid())]
                )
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
        return host_events([path for path in self.files if path.exists()])


def main(argv: list[str] | None = None) -> None:
    args = sys.argv[1:] if argv is None else argv
    if len(args) not in (2, 3) or not args[0].isdigit():
        print("usage: python -m hydro.graph.hostprobe CPU OUT [PARENT_PID]", file=sys.stderr)
        raise SystemExit(2)
    probe(int(args[0]), Path(args[1]), int(args[2]) if len(args) == 3 else None)


if __name__ == "__main__":
    main()
