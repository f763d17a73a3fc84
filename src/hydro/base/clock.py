"""The sample clock of the control loop: sample k is taken at t_k = k·T, and every block works on it.

Every block, in-process loop and graph node forms time from the sample index k and the control period T
the same way, so a set-point, a stamp or an event time cannot differ between them by round-off
(docs/graph.md: one sample per control period; docs/assumptions.md: why T = 2 ms).
"""

from __future__ import annotations

import math

#: Control period T [s] (500 Hz). Assumed: the thesis gives none; docs/assumptions.md says why 2 ms.
CONTROL_PERIOD = 0.002
#: Control periods a scenario and a node accept [s]: a hydraulic servo loop sampled at 10 kHz … 10 Hz (the
#: plant further needs a whole number of its integrator steps per period, hydro.scenario.wiring).
PERIOD_RANGE = (1e-4, 0.1)

#: How far [in periods] a time may lie past a sample instant and still count as that sample: round-off of
#: t = k·T written in decimal (0.102 s is 51.00000000000001 periods of 2 ms).
ROUND_OFF_PERIODS = 1e-9


def sample_time(k: int, period: float) -> float:
    """t_k = k·T, the time at which every set-point of period k is evaluated."""
    return k * period


def sample_stamp_ns(k: int, period: float) -> int:
    """The stamp of sample k on the node graph [ns]: round(k·T·1e9), the same integer in every node."""
    return round(k * period * 1e9)


def sample_index(t_ns: int, period: float) -> int:
    """Return k of the sample stamped ``t_ns`` [ns] (inverse of :func:`sample_stamp_ns`)."""
    return round(t_ns / (period * 1e9))


def sample_at(t: float, period: float) -> int:
    """Return the first sample k with t_k ≥ t (to round-off).

    It is the sample from which a change at time ``t`` [s] acts. A plate event at t is applied when the
    plant is advanced from this sample on.
    """
    return math.ceil(t / period - ROUND_OFF_PERIODS)


#: How a node turns the stamps of the samples it receives into the scenario's time (its ``time_base``):
#: ``grid`` — the stamp is t_k = k·T from t_0 = 0 (the simulator, in lockstep and in realtime: the
#: bit-identity of the lockstep graph rests on it); ``first_sample`` — the stamp is the driver's own clock (a
#: hardware driver stamps ROS time: neither counted from 0 nor on a k·T grid), and time runs from the first
#: sample received.
TIME_BASES: tuple[str, ...] = ("grid", "first_sample")


class StampClock:
    """The scenario time and sample index of a received stamp [ns], on one of :data:`TIME_BASES`.

    ``grid``: t = k·T with k = :func:`sample_index` (exactly as the in-process runner forms it).
    ``first_sample``: the first stamp seen is t = 0; later ones are their distance from it, the index the
    nearest whole number of periods (``time`` is the distance itself, not rounded: a hardware driver's
    timer jitters, and a velocity estimated from encoder edges wants the true interval).
    """

    def __init__(self, period: float, base: str = "grid") -> None:
        if base not in TIME_BASES:
            raise ValueError(f"time_base must be one of {TIME_BASES}, got {base!r}")
        self.period = period
        self.base = base
        self.origin_ns: int | None = None if base == "first_sample" else 0

    def _offset(self, t_ns: int) -> int:
        if self.origin_ns is None:
            self.origin_ns = t_ns
        return t_ns - self.origin_ns

    def index(self, t_ns: int) -> int:
        """The sample index k of stamp ``t_ns`` (k = 0 at the first sample on ``first_sample``)."""
        return sample_index(self._offset(t_ns), self.period)

    def time(self, t_ns: int) -> float:
        """The scenario time of stamp ``t_ns`` [s]: k·T on ``grid``, the time since the first sample else."""
        if self.base == "grid":
            return sample_time(self.index(t_ns), self.period)
        return self._offset(t_ns) * 1e-9

    def stamp(self, k: int) -> int:
        """The stamp [ns] sample k carries (``first_sample``: the first stamp + k·T, a prediction)."""
        return self._offset_origin() + sample_stamp_ns(k, self.period)

    def _offset_origin(self) -> int:
        return 0 if self.origin_ns is None else self.origin_ns
