"""The stall records of a graph, on one clock (CLOCK_MONOTONIC, shared by the processes of one machine).

- the driver's chain times (its ``chain_times_file``): per sample k, when the driver published it and when
  the first command it accepted for it arrived — the chain's latency on the driver's own clock;
- each node's stall events (its ``stall_report`` parameter): the moments its spinning thread did not serve
  its inputs (a garbage collection, a callback that ran long, a wait for a CPU), logged on exit as
  ``[hydro-stall]`` lines.

The nodes write these records; :mod:`hydro.bench.stall_analysis` reads and analyses them.
"""

from __future__ import annotations

import os
import re
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

#: Node events shorter than this are not recorded [ns] (a period is 2-5 ms).
EVENT_THRESHOLD_NS = 2_000_000
STALL_TAG = "[hydro-stall]"
KINDS = ("gc", "callback", "cpu_wait", "host")  #: host: hydro.bench.hostprobe

_LINE = re.compile(re.escape(STALL_TAG) + r" kind=(\w+) start_ns=(\d+) duration_ms=([0-9.]+) detail=(.*)$")


@dataclass(frozen=True)
class StallEvent:
    """A moment a node's spinning thread did not serve its inputs."""

    node: str
    kind: str  #: one of :data:`KINDS`
    start_ns: int  #: CLOCK_MONOTONIC
    duration_ms: float
    detail: str

    @property
    def end_ns(self) -> int:
        """The moment the stall ended [ns] (CLOCK_MONOTONIC)."""
        return self.start_ns + round(self.duration_ms * 1e6)

    def line(self) -> str:
        """Return the event as the ``[hydro-stall]`` log line :func:`parse_events` reads back."""
        return (
            f"{STALL_TAG} kind={self.kind} start_ns={self.start_ns} duration_ms={self.duration_ms:.3f} "
            f"detail={self.detail}"
        )


def parse_events(node: str, text: str) -> list[StallEvent]:
    """The ``[hydro-stall]`` lines of a node's log."""
    events = []
    for line in text.splitlines():
        match = _LINE.search(line)
        if match:
            kind, start, duration, detail = match.groups()
            events.append(StallEvent(node, kind, int(start), float(duration), detail.strip()))
    return events


def events_in(log_dir: Path) -> list[StallEvent]:
    """Every node's stall events from the logs of a graph run (``<name>.log``)."""
    events: list[StallEvent] = []
    for path in sorted(log_dir.glob("*.log")):
        events += parse_events(path.stem, path.read_text(errors="replace"))
    return events


CHAIN_TIMES_HEADER = "k,published_ns,answered_ns"


def write_chain_times(path: Path, rows: Iterable[tuple[int, int, int]]) -> None:
    """(k, published, answered) rows (answered −1: never), written whole then renamed."""
    part = path.with_name(path.name + ".part")
    with open(part, "w") as out:
        out.write(CHAIN_TIMES_HEADER + "\n")
        out.writelines(f"{k},{p},{a}\n" for k, p, a in rows)
    os.replace(part, path)


def read_chain_times(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A driver's ``chain_times_file``: sample indices, publication and answer times [ns] (−1: none)."""
    rows = path.read_text().splitlines()
    if not rows or rows[0] != CHAIN_TIMES_HEADER:
        raise ValueError(f"{path} is not a driver chain-times file (header {rows[:1]})")
    table = np.array([[int(v) for v in row.split(",")] for row in rows[1:]], dtype=np.int64).reshape(-1, 3)
    return table[:, 0], table[:, 1], table[:, 2]
