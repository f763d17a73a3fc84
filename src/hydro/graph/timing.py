"""How fast a graph stepped: simulated time over wall time, and the wall time each control period took.

The same figures come from the lockstep driver's own clock (it reports them on ``diagnostics`` when the
scenario completes) and from a bag's receive times (``hydro bench graph`` cross-checks the two).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

QUANTILES = (("p50", 50), ("p90", 90), ("p99", 99), ("max", 100))


def step_timing(steps: Sequence[int], wall_ns: Sequence[int], period: float) -> dict[str, Any]:
    """Sample indices ``steps`` (ascending) first published at monotonic ``wall_ns`` → the real-time
    factor between the first and the last of them and the wall time per control period [ms] (a gap of
    several samples counts as that many periods)."""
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
