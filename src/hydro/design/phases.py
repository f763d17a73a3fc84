"""Where the time of a design command goes: wall and CPU time per phase, with the machine's load and steal.

A map's report ends with this table (``report.md``, "Timing"). CPU time is counted twice over: this
process's (:func:`time.process_time`) and the CPU time the worker processes report for the work they did
in the phase (each case's row, each figure), so a slow phase on a busy machine (wall far above CPU) is told
from an expensive one. Load is the 1-minute load average; steal the share of the CPUs' time the hypervisor
gave to other guests (``/proc/stat``) over the command.
"""

from __future__ import annotations

import contextlib
import os
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

from hydro.base.timing import cpu_times, steal_percent


@dataclass
class Phase:
    """One timed phase of a command: its name, wall time and CPU time here and in workers [s]."""

    name: str
    wall_s: float = 0.0
    cpu_s: float = 0.0  #: this process
    worker_cpu_s: float = 0.0  #: the worker processes, as they report it


def _load() -> float:
    try:
        return os.getloadavg()[0]
    except OSError:
        return float("nan")


class Phases:
    """The phases of one command, in order; ``with phases("runs") as phase: …`` times one."""

    def __init__(self) -> None:
        self.phases: list[Phase] = []
        self._wall = time.perf_counter()
        self._cpu = time.process_time()
        self._stat = cpu_times()
        self.load_start = _load()

    @contextlib.contextmanager
    def __call__(self, name: str) -> Iterator[Phase]:
        """Time the phase ``name`` (wall and CPU time here) while the block runs, then keep it."""
        phase = Phase(name)
        wall, cpu = time.perf_counter(), time.process_time()
        try:
            yield phase
        finally:
            phase.wall_s += time.perf_counter() - wall
            phase.cpu_s += time.process_time() - cpu
            self.phases.append(phase)

    def summary(self) -> dict[str, float]:
        """Totals so far: wall, CPU here, CPU in workers, load at the start and now, steal [%]."""
        return {
            "wall_s": time.perf_counter() - self._wall,
            "cpu_s": time.process_time() - self._cpu,
            "worker_cpu_s": sum(p.worker_cpu_s for p in self.phases),
            "load_start": self.load_start,
            "load_end": _load(),
            "steal_percent": steal_percent(self._stat, cpu_times()),
        }

    def lines(self) -> list[str]:
        """The timing table (markdown) of the phases so far."""
        total = self.summary()
        lines = [
            "| phase | wall (s) | CPU here (s) | CPU in workers (s) |",
            "|---|---|---|---|",
            *(f"| {p.name} | {p.wall_s:.2f} | {p.cpu_s:.2f} | {p.worker_cpu_s:.2f} |" for p in self.phases),
            f"| **total** | {total['wall_s']:.2f} | {total['cpu_s']:.2f} | {total['worker_cpu_s']:.2f} |",
            "",
            f"Load (1-minute average) {total['load_start']:.1f} at the start, {total['load_end']:.1f} at "
            f"the end; CPU steal {total['steal_percent']:.1f} % over the command; "
            f"{os.cpu_count()} CPUs. Wall far above CPU is time spent waiting for a core.",
        ]
        return lines


def timed_call(job: tuple[Callable[..., Any], tuple[Any, ...]]) -> tuple[Any, float]:
    """Return ``function(*args)`` of ``job`` → (its value, the CPU time it took in this process).

    A module-level function, so a worker process can be handed it.
    """
    function, args = job
    cpu = time.process_time()
    value = function(*args)
    return value, time.process_time() - cpu
