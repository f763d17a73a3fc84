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
    """k of the sample stamped ``t_ns`` [ns] (inverse of :func:`sample_stamp_ns`)."""
    return round(t_ns / (period * 1e9))


def sample_at(t: float, period: float) -> int:
    """The first sample k with t_k ≥ t (to round-off): the sample from which a change at time ``t`` [s]
    acts. A plate event at t is applied when the plant is advanced from this sample on."""
    return math.ceil(t / period - ROUND_OFF_PERIODS)
