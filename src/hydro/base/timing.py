"""How fast a graph stepped: simulated time over wall time, and the wall time each control period took.

The same figures come from the lockstep driver's own clock (it reports them on ``diagnostics`` when the
scenario completes) and from a bag's receive times (``hydro bench graph`` cross-checks the two).
"""

from __future__ import annotations

import os
import platform
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

QUANTILES = (("p50", 50), ("p90", 90), ("p99", 99), ("max", 100))


def step_timing(steps: Sequence[int], wall_ns: Sequence[int], period: float) -> dict[str, Any]:
    """Return the real-time factor and the wall time per control period [ms] of timed samples.

    Sample indices ``steps`` (ascending) first published at monotonic ``wall_ns`` → the real-time factor
    between the first and the last of them and the wall time per control period [ms] (a gap of several
    samples counts as that many periods).
    """
    k = np.asarray(steps, dtype=float)
    wall = np.asarray(wall_ns, dtype=float)
    if k.shape != wall.shape or k.size < 3:
        raise ValueError(f"need at least 3 timed samples with one wall time each, got {k.size} / {wall.size}")
    if np.any(np.diff(k) <= 0):
        raise ValueError("sample indices must be strictly ascending")
    span = (wall[-1] - wall[0]) * 1e-9
    per_period_ms = np.diff(wall) * 1e-6 / np.diff(k)
    return {
        "steady_real_time_factor": round((k[-1] - k[0]) * period / span, 3) if span > 0 else float("nan"),
        "wall_per_period_ms": {q: round(float(np.percentile(per_period_ms, p)), 3) for q, p in QUANTILES},
        "timed_periods": int(k[-1] - k[0]),
    }


def timing_values(timing: dict[str, Any]) -> dict[str, object]:
    """Return :func:`step_timing` as flat key/values (``wall_per_period_ms_p50`` …).

    That is how the driver reports it on ``diagnostics``; :func:`timing_from_values` reads it back.
    """
    values: dict[str, object] = {}
    for key, value in timing.items():
        if isinstance(value, dict):
            values.update({f"{key}_{q}": v for q, v in value.items()})
        else:
            values[key] = value
    return values


def timing_from_values(values: dict[str, str]) -> dict[str, Any]:
    """The inverse of :func:`timing_values`, from the strings a diagnostic carries."""
    return {
        "steady_real_time_factor": float(values["steady_real_time_factor"]),
        "wall_per_period_ms": {q: float(values[f"wall_per_period_ms_{q}"]) for q, _ in QUANTILES},
        "timed_periods": int(values["timed_periods"]),
    }


STEP_TIMES_HEADER = "k,monotonic_ns"


def write_step_times(path: Path, stepped: Iterable[tuple[int, int]]) -> None:
    """Write (sample k, monotonic ns) rows as the CSV a driver's ``step_times_file`` is.

    The file is written whole, then renamed, so a reader never sees half a file.
    """
    part = path.with_name(path.name + ".part")
    with open(part, "w") as out:
        out.write(STEP_TIMES_HEADER + "\n")
        out.writelines(f"{k},{ns}\n" for k, ns in stepped)
    os.replace(part, path)


def read_step_times(path: Path) -> tuple[list[int], list[int]]:
    """A driver's ``step_times_file``: sample indices and their CLOCK_MONOTONIC times [ns]."""
    rows = path.read_text().splitlines()
    if not rows or rows[0] != STEP_TIMES_HEADER:
        raise ValueError(f"{path} is not a driver step-times file (header {rows[:1]})")
    pairs = [tuple(int(v) for v in row.split(",")) for row in rows[1:]]
    return [p[0] for p in pairs], [p[1] for p in pairs]


def steal_windows(
    steps: Sequence[int],
    wall_ns: Sequence[int],
    stat: Sequence[tuple[int, int, int]],
    window_s: float = 0.2,
) -> list[tuple[float, float]]:
    """Return the host's steal against the graph's pace, window by window.

    ``stat`` = (monotonic ns, steal jiffies, total jiffies) samples of ``/proc/stat`` taken while samples
    ``steps`` went out at ``wall_ns`` (the same clock) → per window of at least ``window_s`` between two
    stat samples, (steal [% of all CPU time], wall time per control period [ms]). Windows with fewer than
    two timed samples or no CPU time are left out.
    """
    k = np.asarray(steps, dtype=np.int64)
    wall = np.asarray(wall_ns, dtype=np.int64)
    if k.shape != wall.shape:
        raise ValueError(f"need one wall time per sample, got {k.size} / {wall.size}")
    if window_s <= 0:
        raise ValueError(f"window_s must be > 0, got {window_s}")
    out: list[tuple[float, float]] = []
    start = 0
    for end in range(1, len(stat)):
        if stat[end][0] - stat[start][0] < window_s * 1e9:
            continue
        (t0, steal0, total0), (t1, steal1, total1) = stat[start], stat[end]
        start = end
        inside = np.flatnonzero((wall >= t0) & (wall < t1))
        if inside.size < 2 or total1 <= total0:
            continue
        first, last = inside[0], inside[-1]
        per_period_ms = (wall[last] - wall[first]) * 1e-6 / (k[last] - k[first])
        out.append((100.0 * (steal1 - steal0) / (total1 - total0), float(per_period_ms)))
    return out


def steal_model(windows: Sequence[tuple[float, float]], period: float) -> dict[str, Any]:
    """Fit a least-squares line through (steal %, wall per period ms) windows (:func:`steal_windows`).

    Returned are the wall time per period at no steal (extrapolated where no window had none), what each %
    of steal adds, and the steal above which the graph falls below real time (``None`` when steal does not
    slow it).
    """
    if len(windows) < 3:
        raise ValueError(f"need at least 3 windows, got {len(windows)}")
    steal, per_period = (np.array(v, dtype=float) for v in zip(*windows, strict=True))
    period_ms = period * 1e3
    out: dict[str, Any] = {
        "windows": len(windows),
        "steal_percent_range": [round(float(steal.min()), 1), round(float(steal.max()), 1)],
    }
    if np.ptp(steal) == 0.0:  # a host that steals nothing (or always the same): no line, only the pace
        return {**out, "wall_per_period_ms": round(float(per_period.mean()), 3), "ms_per_steal_percent": None}
    slope, intercept = (float(v) for v in np.polyfit(steal, per_period, 1))
    return {
        **out,
        "wall_per_period_ms_at_no_steal": round(intercept, 3),
        "ms_per_steal_percent": round(slope, 4),
        "correlation": round(float(np.corrcoef(steal, per_period)[0, 1]), 2),
        "real_time_factor_at_no_steal": round(period_ms / intercept, 2) if intercept > 0 else None,
        "real_time_below_steal_percent": round((period_ms - intercept) / slope, 1) if slope > 0 else None,
    }


def machine() -> str:
    """The machine a figure was measured on, in one line: architecture, system, cores, load average."""
    load = os.getloadavg()[0]
    return f"{platform.machine()} {platform.system()}, {os.cpu_count()} cores, load average {load:.2f}"


def cpu_times(cpu: int | None = None) -> tuple[int, int]:
    """(steal, total) jiffies of all CPUs so far, or of ``cpu`` (/proc/stat; zeros where there is none)."""
    label = "cpu" if cpu is None else f"cpu{cpu}"
    try:
        lines = Path("/proc/stat").read_text().splitlines()
        fields = next([int(v) for v in line.split()[1:]] for line in lines if line.split()[0] == label)
    except (OSError, ValueError, StopIteration, IndexError):
        return 0, 0
    return (fields[7] if len(fields) > 7 else 0), sum(fields[:8])


def steal_percent(before: tuple[int, int], after: tuple[int, int]) -> float:
    """Return the share of CPU time the hypervisor gave to other guests meanwhile [%].

    On a shared host this, not the load average, is what makes the same graph run at different speeds from
    one minute to the next.
    """
    total = after[1] - before[1]
    return round(100.0 * (after[0] - before[0]) / total, 1) if total > 0 else 0.0
