"""Stall analysis of a realtime chain (hydro.base.stalls, hydro.graph.stalls) on hand-made chain times
and node events."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hydro.base.stalls import StallEvent, parse_events, read_chain_times, write_chain_times
from hydro.graph.stalls import Stall, attribute, chain_stalls

T = 0.005
MS = 1_000_000


def _chain(n: int, latency_ms: float = 1.0) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    k = np.arange(n)
    published = 10_000 * MS + k * 5 * MS
    return k, published, published + round(latency_ms * MS)


def test_a_steady_chain_has_no_stall_and_its_latency_and_gaps_are_the_periods() -> None:
    figures, stalls = chain_stalls(*_chain(1000), T)
    assert stalls == [] and figures["missed_periods"] == 0 and figures["answered"] == 1000
    assert figures["chain_latency_ms"]["max"] == 1.0 and figures["command_gap_ms"]["max"] == 5.0


def test_a_late_answer_is_a_stall_of_its_gap_beyond_the_period_and_misses_periods() -> None:
    k, published, answered = _chain(1000)
    answered[500:560] = -1  # 60 samples unanswered (the first-sample load of a node)
    answered[560] = published[560] + 2 * MS
    figures, stalls = chain_stalls(k, published, answered, T)
    assert len(stalls) == 1 and figures["missed_periods"] == 60
    assert stalls[0].gap_ms == (560 - 499) * 5.0 + 1.0  # from answer 499 to answer 560
    assert figures["longest_stall_ms"] == stalls[0].stall_ms == stalls[0].gap_ms - 5.0


def test_chain_times_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "chain.csv"
    k, published, answered = _chain(10)
    answered[3] = -1
    write_chain_times(path, zip(k.tolist(), published.tolist(), answered.tolist(), strict=True))
    back = read_chain_times(path)
    assert all(np.array_equal(a, b) for a, b in zip(back, (k, published, answered), strict=True))


def test_a_stall_is_attributed_to_the_node_events_that_overlap_it() -> None:
    gc = StallEvent("indirect_adaptive", "gc", 100 * MS, 40.0, "generation 2, 5 objects collected")
    wait = StallEvent("task", "cpu_wait", 300 * MS, 3.0, "runnable but waiting for a CPU")
    line = gc.line()
    assert parse_events("indirect_adaptive", f"[INFO] [1.0] [indirect_adaptive]: {line}") == [gc]
    stall = Stall(90 * MS, 150 * MS, 5.0)
    assert attribute(stall, [gc, wait]).startswith("indirect_adaptive: gc 40.0 ms")
    assert "no node recorded" in attribute(Stall(200 * MS, 250 * MS, 5.0), [gc, wait])
