"""Stalls of a realtime chain: when the valves went without a fresh command, for how long, and why.

Two records, one clock (CLOCK_MONOTONIC, shared by the processes of one machine):

- the driver's chain times (its ``chain_times_file``): per sample k, when the driver published it and when
  the first command it accepted for it arrived — the chain's latency on the driver's own clock (a recorder
  that falls behind cannot distort it);
- each node's stall events (its ``stall_report`` parameter): the moments its spinning thread did not serve
  its inputs — a garbage collection, a callback that ran long, a wait for a CPU while runnable (the
  kernel's run delay, ``/proc/thread-self/schedstat``) — logged on exit as ``[hydro-stall]`` lines.

:func:`chain_stalls` finds the stalls (the gaps between accepted commands longer than a period by
:data:`STALL_MS` or more) and :func:`attribute` names what the nodes were doing meanwhile.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hydro.base.stalls import StallEvent, events_in, read_chain_times
from hydro.bench.hostprobe import holders_during, read_holders

#: A gap between accepted commands longer than one period by this much is a stall [ms] (the issue's
#: target: none over 10 ms in 10 min on a quiet machine).
STALL_MS = 10.0


@dataclass(frozen=True)
class Stall:
    """The valves went without a fresh command from ``start_ns`` to ``end_ns`` (two accepted commands)."""

    start_ns: int
    end_ns: int
    period_ms: float

    @property
    def gap_ms(self) -> float:
        """The time between the two accepted commands [ms]."""
        return (self.end_ns - self.start_ns) * 1e-6

    @property
    def stall_ms(self) -> float:
        """How much longer than one period the gap was."""
        return self.gap_ms - self.period_ms


def chain_stalls(
    k: Sequence[int] | np.ndarray,
    published_ns: Sequence[int] | np.ndarray,
    answered_ns: Sequence[int] | np.ndarray,
    period: float,
    stall_ms: float = STALL_MS,
) -> tuple[dict[str, Any], list[Stall]]:
    """Return the chain's latency, missed periods, the driver's own lateness and the stalls.

    Latency (answer − publication), missed periods (answered after the next sample went out, or never),
    the driver's own lateness (publication gaps beyond a period) and the stalls, longest first.
    """
    k, pub, ans = (np.asarray(a, dtype=np.int64) for a in (k, published_ns, answered_ns))
    if k.size < 3:
        raise ValueError(f"need at least 3 samples, got {k.size}")
    answered = ans >= 0
    latency_ms = (ans[answered] - pub[answered]) * 1e-6
    next_pub = np.append(pub[1:], np.iinfo(np.int64).max)
    missed = int(np.sum(~answered[:-1] | (ans[:-1] > next_pub[:-1])))
    arrivals = np.sort(ans[answered])
    period_ms = period * 1e3
    gaps = np.diff(arrivals) * 1e-6
    order = np.argsort(gaps)[::-1]
    stalls = [
        Stall(int(arrivals[i]), int(arrivals[i + 1]), period_ms)
        for i in order
        if gaps[i] - period_ms > stall_ms
    ]
    late = np.diff(pub) * 1e-6 - period_ms
    longest = int(np.argmax(gaps)) if gaps.size else 0
    figures = {
        "samples": int(k.size),
        "answered": int(answered.sum()),
        "chain_latency_ms": _quantiles(latency_ms),
        "missed_periods": missed,
        "command_gap_ms": _quantiles(gaps),
        "driver_late_ms": _quantiles(late),
        "stalls_over_ms": stall_ms,
        "stalls": len(stalls),
        "longest_stall_ms": round(float(gaps[longest] - period_ms), 3) if gaps.size else 0.0,
        "longest_stall_at_s": round(float((arrivals[longest] - pub[0]) * 1e-9), 3) if gaps.size else 0.0,
    }
    return figures, stalls


def _quantiles(values: np.ndarray) -> dict[str, float]:
    if values.size == 0:
        return {}
    return {
        q: round(float(np.percentile(values, p)), 3)
        for q, p in (("p50", 50), ("p99", 99), ("p99.9", 99.9), ("max", 100))
    }


def beyond_host(stall: Stall, host: Sequence[StallEvent], margin_ns: int = 2_000_000) -> float:
    """Return how much of ``stall`` [ms] the host does not explain.

    That is the stall less the longest host gap (:mod:`hydro.bench.hostprobe`) overlapping it (widened by
    ``margin_ns``): what the chain would have stalled had every CPU run on time.
    """
    lo, hi = stall.start_ns - margin_ns, stall.end_ns + margin_ns
    paused = max((e.duration_ms for e in host if min(hi, e.end_ns) > max(lo, e.start_ns)), default=0.0)
    return max(0.0, stall.stall_ms - paused)


def attribute(stall: Stall, events: Sequence[StallEvent], margin_ns: int = 2_000_000) -> str:
    """Return what the nodes were doing during ``stall``.

    The events overlapping it (widened by ``margin_ns``), longest overlap first; or that no node recorded
    anything (then the middleware or the host: another process holding the CPUs, the hypervisor's steal).
    """
    lo, hi = stall.start_ns - margin_ns, stall.end_ns + margin_ns
    overlaps = []
    for e in events:
        overlap = min(hi, e.end_ns) - max(lo, e.start_ns)
        if overlap > 0:
            overlaps.append((overlap, e))
    if not overlaps:
        return (
            "no node recorded a garbage collection, a long callback or a wait for a CPU meanwhile: "
            "the middleware or the host (another process, the hypervisor's steal)"
        )
    overlaps.sort(key=lambda o: -o[0])
    return "; ".join(f"{e.node}: {e.kind} {e.duration_ms:.1f} ms ({e.detail})" for _, e in overlaps[:4]) + (
        f"; {len(overlaps) - 4} more" if len(overlaps) > 4 else ""
    )


def stall_report(
    chain_times: Path,
    log_dir: Path,
    period: float,
    stall_ms: float = STALL_MS,
    listed: int = 5,
    host: Sequence[StallEvent] | None = None,
    holders: Path | None = None,
) -> dict[str, Any]:
    """Return :func:`chain_stalls` of a driver's chain-times file, the longest stalls attributed.

    The longest stalls are attributed to the nodes' events (:func:`events_in` ``log_dir``) and, given the
    ``host`` events of the same run (:mod:`hydro.bench.hostprobe`: the moments a CPU ran none of the
    machine's threads), the stalls that are the chain's own: each stall less the longest host gap beside it
    (:func:`beyond_host`) — ``longest_stall_beyond_host_ms`` and ``stalls_beyond_host``, those still over
    ``stall_ms``. Given the holders' file of the same run (:func:`hydro.bench.hostprobe.holders_during`),
    each listed stall's cause also names the threads that ran most meanwhile: who held the CPUs a node
    waited for.
    """
    times = read_chain_times(chain_times)
    figures, stalls = chain_stalls(*times, period, stall_ms)
    ran = read_holders(holders) if holders is not None else None
    events = [*events_in(log_dir), *(host or ())]
    if host is not None:
        _, gaps = chain_stalls(*times, period, 0.0)  # every gap beyond a period, longest first
        longest = 0.0
        for gap in gaps:
            if gap.stall_ms <= longest:
                break  # longest first: no later one can beat it
            longest = max(longest, beyond_host(gap, host))
        figures["stalls_beyond_host"] = sum(1 for s in stalls if beyond_host(s, host) > stall_ms)
        figures["longest_stall_beyond_host_ms"] = round(longest, 3)
    start = int(times[1][0])
    figures["longest"] = [
        {
            "at_s": round((s.start_ns - start) * 1e-9, 3),
            "stall_ms": round(s.stall_ms, 3),
            "cause": "; ".join(
                c for c in (attribute(s, events), ran and holders_during(ran, s.start_ns, s.end_ns)) if c
            ),
        }
        for s in stalls[:listed]
    ]
    counts: dict[str, int] = {}
    worst: dict[str, float] = {}
    for e in events:
        key = f"{e.node}:{e.kind}"
        counts[key] = counts.get(key, 0) + 1
        worst[key] = max(worst.get(key, 0.0), e.duration_ms)
    figures["node_events"] = {key: {"count": counts[key], "max_ms": worst[key]} for key in sorted(counts)}
    return figures
