"""Benchmark set-points of ch. 4.2 and the metrics taken on them."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.control.setpoints import benchmark
from hydro.studies import position_metrics as metrics

DT = CONTROL_PERIOD


def test_ramp_velocity_is_the_slope_and_the_step_is_a_jump() -> None:
    b = benchmark("large_step_ramp", DT)
    slope = np.diff(b.q_d) / DT
    step = np.abs(np.diff(b.q_d)) > math.radians(1.0)
    assert np.flatnonzero(step).size == 1
    np.testing.assert_allclose(slope[~step], b.qd_d[:-1][~step], atol=1e-9)
    assert np.all(b.qdd_d == 0.0)


@pytest.mark.parametrize("name", ["large_sine", "small_sine"])
def test_sine_velocity_and_acceleration_are_the_derivatives(name: str) -> None:
    b = benchmark(name, DT)
    inside = (b.t[1:] > 1.0 + DT) & (b.t[1:] < 11.0 - DT)
    for x, dx in ((b.q_d, b.qd_d), (b.qd_d, b.qdd_d)):
        central = (np.diff(x) / DT)[inside]
        mid = (0.5 * (dx[1:] + dx[:-1]))[inside]
        # midpoint rule error of a sine at 1 Hz: (2π)²·DT²/12 relative, plus the linear envelope
        assert np.max(np.abs(central - mid)) <= np.max(np.abs(dx)) * (2 * math.pi * DT) ** 2 / 8


def test_small_inputs_are_tenfold_smaller() -> None:
    for kind in ("step_ramp", "sine"):
        large, small = benchmark(f"large_{kind}", DT), benchmark(f"small_{kind}", DT)
        np.testing.assert_allclose(small.q_d, 0.1 * large.q_d, rtol=1e-12, atol=1e-15)


def test_large_step_happens_at_8_s_as_in_the_thesis() -> None:
    b = benchmark("large_step_ramp", DT)
    assert b.steps == (8.0,)
    assert math.degrees(b.q_d[b.t < 8.0][-1] - b.q_d[b.t >= 8.0][0]) == pytest.approx(10.0)


def test_sine_tracking_window_ends_where_peak_to_peak_falls_to_0_2_deg() -> None:
    b = benchmark("small_sine", DT)  # A0 = 0.15 deg, linear fall over 10 s: 2A = 0.2 deg at t = 1 + 10/3 s
    assert b.tracking[0][1] == pytest.approx(1.0 + 10.0 / 3.0)


def test_metrics_of_a_hand_made_response() -> None:
    b = benchmark("large_step_ramp", DT)
    lag = math.radians(0.1)
    q = b.q_d - lag * (b.qd_d > 0)  # lags the ramp by 0.1 deg, perfect elsewhere
    bump = (b.t > 8.0) & (b.t < 8.5)
    q = np.where(bump, q - math.radians(0.3), q)  # overshoots the downward step by 0.3 deg for 0.5 s
    m = metrics.all_metrics(b.t, b.q_d, q, b)
    assert m["max_tracking_error_deg"] == pytest.approx(0.1)
    assert m["rms_tracking_error_deg"] == pytest.approx(0.1)
    assert m["overshoot_deg"] == pytest.approx(0.3)
    assert m["steady_state_error_deg"] == pytest.approx(0.0, abs=1e-12)
    assert m["settling_time_s"] == pytest.approx(0.5, abs=DT)
    assert m["hunting_amplitude_deg"] == pytest.approx(0.0, abs=1e-12)


def test_hunting_is_half_the_peak_to_peak_and_unsettled_gives_none() -> None:
    b = benchmark("small_step_ramp", DT)
    hunt = math.radians(0.04) * np.sign(np.sin(2 * math.pi * 0.7 * b.t))
    q = b.q_d + np.where(b.t > 8.0, hunt + math.radians(0.10), 0.0)
    m = metrics.all_metrics(b.t, b.q_d, q, b)
    assert m["hunting_amplitude_deg"] == pytest.approx(0.04)
    assert m["steady_state_error_deg"] == pytest.approx(0.14)
    assert m["settling_time_s"] is None


def test_a_transient_that_dies_out_before_the_last_two_seconds_is_not_hunting() -> None:
    b = benchmark("small_step_ramp", DT)  # last regulation window 8-14 s: hunting is measured over 12-14 s
    swing = math.radians(1.0) * np.exp(-(b.t - 8.0) / 0.5) * np.cos(2 * math.pi * 0.5 * (b.t - 8.0))
    q = b.q_d + np.where(b.t > 8.0, swing, 0.0)  # a wind-up swing: 2.5e-3 deg at 11 s, 3.4e-4 deg at 12 s
    assert metrics.all_metrics(b.t, b.q_d, q, b)["hunting_amplitude_deg"] < 1e-3
    late = np.where(b.t > 12.5, math.radians(0.04) * np.sign(np.sin(2 * math.pi * 0.7 * b.t)), 0.0)
    assert metrics.all_metrics(b.t, b.q_d, q + late, b)["hunting_amplitude_deg"] == pytest.approx(
        0.04, rel=1e-3
    )


def test_control_jumps_count_only_changes_above_one_volt_inside_tracking_windows() -> None:
    b = benchmark("small_sine", DT)
    u = np.zeros_like(b.t)
    inside = (b.t > 2.0) & (b.t < 3.0)
    u[inside & (np.arange(len(b.t)) % 2 == 0)] = 0.9  # a 0.9 V step every period: below the threshold
    assert metrics.control_jumps_per_s(b.t, u, b) == 0.0
    u[inside & (np.arange(len(b.t)) % 50 == 0)] = 2.0  # 10 × per second, two jumps each (up and down)
    span = b.tracking[0][1] - b.tracking[0][0]
    n = np.count_nonzero(inside & (np.arange(len(b.t)) % 50 == 0))
    assert metrics.control_jumps_per_s(b.t, u, b) == pytest.approx(2 * n / span)
    u_late = np.where(
        b.t > b.tracking[0][1] + 0.5, 3.0 * np.sign(np.sin(100 * b.t)), 0.0
    )  # outside the window
    assert metrics.control_jumps_per_s(b.t, u_late, b) == 0.0
