"""The encoder-edge velocity estimate."""

from __future__ import annotations

import math

import numpy as np

from hydro.base.clock import CONTROL_PERIOD
from hydro.control.velocity import estimate_velocity, new_estimator_state

DT = CONTROL_PERIOD
RES = math.radians(0.028)
WINDOW = 0.02


def run(true_q: np.ndarray) -> np.ndarray:
    state, edge_t, edge_q = new_estimator_state(1)
    measured = np.floor(true_q / RES) * RES
    return np.array(
        [
            estimate_velocity(state[0], edge_t[0], edge_q[0], k * DT, measured[k], RES, WINDOW)
            for k in range(len(true_q))
        ]
    )


def test_constant_speed_is_estimated_to_the_timing_resolution() -> None:
    t = np.arange(2000) * DT
    for speed_deg in (0.3, 2.0, 14.0):
        speed = math.radians(speed_deg)
        v = run(0.3 * RES + speed * t)
        settled = v[t > 0.5]
        # edge times are known to one control period over a span of at least the window (or one edge interval)
        span = max(WINDOW, RES / speed)
        assert np.max(np.abs(settled - speed)) <= speed * DT / (span - DT) * 1.01


def test_estimate_is_zero_before_any_motion() -> None:
    assert np.all(run(np.full(200, 0.4 * RES)) == 0.0)


def test_estimate_decays_to_zero_when_the_joint_sticks() -> None:
    t = np.arange(3000) * DT
    speed = math.radians(5.0)
    q = 0.5 * RES + np.where(t < 1.0, speed * t, speed * 1.0)
    v = run(q)
    after = t > 1.0
    since = t[after] - 1.0
    # never more than one count per elapsed time since the stop (+ one period for the last edge's stamp)
    assert np.all(np.abs(v[after]) <= RES / np.maximum(since - DT, DT) + 1e-12)
    assert abs(v[-1]) < math.radians(0.02)


def test_estimate_follows_a_reversal() -> None:
    t = np.arange(2000) * DT
    speed = math.radians(3.0)
    q = 0.5 * RES + np.where(t < 2.0, speed * t, speed * (4.0 - t))
    v = run(q)
    assert np.all(v[(t > 0.5) & (t < 2.0)] > 0.0)
    late = t > 2.5
    assert np.max(np.abs(v[late] + speed)) <= speed * DT / (WINDOW - DT) * 1.01
