"""What the driver records for the benchmarks on its own clock (CLOCK_MONOTONIC): no rclpy here.

- Step times: when each sample k ≥ 1 went out (its ``step_times_file``; the step timing on
  ``diagnostics`` once the scenario completes), independent of any subscriber.
- Chain times: per sample k, when it first went out and when its first accepted command arrived (its
  ``chain_times_file``): the chain's latency and stalls (:mod:`hydro.bench.stall_analysis`).
"""

from __future__ import annotations

import time
from collections import deque
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from hydro.base.stalls import write_chain_times
from hydro.base.timing import step_timing, timing_values, write_step_times

TIMED_STEPS = 100_000  # samples whose publication time the driver keeps for its step timing (200 s at 2 ms)
CHAIN_TIMES_MAX = 400_000  # samples the chain-times file can hold (33 min at 5 ms)


class BenchRecords:
    """The step and chain times of one driver run.

    Written to ``step_times_file`` and ``chain_times_file`` ('' = none) at the end; ``warn`` says why a
    file was not written.
    """

    def __init__(
        self,
        period: float,
        last_step: int,
        step_times_file: str,
        chain_times_file: str,
        warn: Callable[[str], None],
    ) -> None:
        self.period = period
        self._step_times_file = step_times_file
        self._chain_times_file = chain_times_file
        self._warn = warn
        #: (k, monotonic ns) when sample k ≥ 1 went out: the driver's own step timing (see timing)
        self._stepped: deque[tuple[int, int]] = deque(maxlen=TIMED_STEPS)
        #: the completed scenario's step timing as diagnostic values (empty while running)
        self.timing_values: dict[str, object] = {}
        #: per sample k: monotonic ns it went out and its first accepted command arrived (chain_times_file)
        self._chain: np.ndarray | None = None
        if chain_times_file:
            rows = last_step + 1 if last_step > 0 else CHAIN_TIMES_MAX
            self._chain = np.full((min(rows, CHAIN_TIMES_MAX), 2), -1, dtype=np.int64)
        self._chain_written = False

    def sent(self, k: int) -> None:
        """Sample ``k`` goes out (the first time counts)."""
        chain = self._chain
        if chain is not None and k < len(chain) and chain[k, 0] < 0:
            chain[k, 0] = time.monotonic_ns()

    def answered(self, k: int) -> None:
        """A command answering sample ``k`` was accepted (the first one counts)."""
        chain = self._chain
        if chain is not None and 0 <= k < len(chain) and chain[k, 1] < 0:
            chain[k, 1] = time.monotonic_ns()

    def stepped(self, k: int) -> None:
        """Sample ``k`` ≥ 1 went out after the plant advanced to it."""
        self._stepped.append((k, time.monotonic_ns()))

    def timing(self) -> dict[str, Any]:
        """Return the real-time factor and wall time per period over the last samples stepped.

        From sample 1 (sample 0 waits for the graph to start), on this driver's clock — independent of any
        subscriber.
        """
        if len(self._stepped) < 3:
            return {}
        steps, wall = zip(*self._stepped, strict=True)
        return step_timing(steps, wall, self.period)

    def complete(self, step: int) -> dict[str, Any]:
        """Close the records of a scenario completed at sample ``step``, returning its step timing.

        The step timing is also kept as :attr:`timing_values`; both files are written.
        """
        timing = self.timing()
        self.timing_values = timing_values(timing)
        self._write_step_times()
        self.write_chain_times(step)
        return timing

    def write_chain_times(self, step: int) -> None:
        """Write the chain times up to sample ``step`` to ``chain_times_file``, once.

        Written when the run completed or the node stops.
        """
        path, chain = self._chain_times_file, self._chain
        if not path or chain is None or self._chain_written:
            return
        self._chain_written = True
        last = min(step, len(chain) - 1)
        rows = ((k, int(chain[k, 0]), int(chain[k, 1])) for k in range(last + 1) if chain[k, 0] >= 0)
        try:
            write_chain_times(Path(path), rows)
        except OSError as exc:
            self._warn(f"chain_times_file {path!r} not written: {exc}")

    def _write_step_times(self) -> None:
        path = self._step_times_file
        if not path:
            return
        try:
            write_step_times(Path(path), self._stepped)
        except OSError as exc:
            self._warn(f"step_times_file {path!r} not written: {exc}")
