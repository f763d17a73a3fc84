"""Force metrics on synthetic traces whose values are known by construction; study output layout."""

from __future__ import annotations

import json
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.scenario.metrics import force_metrics
from hydro.studies.cases import nest
from hydro.studies.force import passes, steady


def _trace(f: np.ndarray, f_r: float = 1000.0, noise: float = 0.0, start: float = 0.0) -> SimpleNamespace:
    t = CONTROL_PERIOD * np.arange(f.size)
    nan = np.full(f.size, np.nan)
    return SimpleNamespace(t=t, f=f, f_r=np.full(f.size, f_r), x_e_hat=nan, k_e_hat=nan,
                           sensor_noise=noise, settle_from=start)  # fmt: skip


def test_second_order_trace_gives_its_overshoot_peak_and_settling() -> None:
    t = CONTROL_PERIOD * np.arange(5000)  # 10 s
    zeta, wn = 0.3, 4.0
    wd = wn * np.sqrt(1 - zeta**2)
    f = 1000.0 * (
        1 - np.exp(-zeta * wn * t) * (np.cos(wd * t) + zeta / np.sqrt(1 - zeta**2) * np.sin(wd * t))
    )
    m = force_metrics(_trace(f))
    expected_overshoot = 1000.0 * np.exp(-zeta * np.pi / np.sqrt(1 - zeta**2))
    assert m["overshoot_n"] == pytest.approx(expected_overshoot, rel=1e-3)
    assert m["peak_force_n"] == pytest.approx(1000.0 + expected_overshoot, rel=1e-3)
    # envelope e^(−ζω t)/√(1−ζ²) falls below 2 % at t = ln(50/√(1−ζ²))/(ζω) ≈ 3.30 s; the trace leaves the
    # band for the last time before that
    envelope_time = np.log(50 / np.sqrt(1 - zeta**2)) / (zeta * wn)
    assert 0.8 * envelope_time < m["settling_time_s"] <= envelope_time
    # the final window starts at 9 s, where the envelope is 1000·e^(−ζω·9)/√(1−ζ²) ≈ 0.02 N
    assert abs(m["steady_state_error_n"]) < 1000.0 * np.exp(-zeta * wn * 9.0) / np.sqrt(1 - zeta**2)
    assert m["time_to_contact_s"] == t[np.argmax(f > 1.0)]  # contact threshold 1 N without noise


def test_limit_cycle_shows_as_hunting_and_mean_error() -> None:
    t = CONTROL_PERIOD * np.arange(5000)
    f = 990.0 + 50.0 * np.sin(2 * np.pi * 5.0 * t)
    m = force_metrics(_trace(f))
    assert m["hunting_amplitude_n"] == pytest.approx(50.0, rel=1e-3)
    assert m["steady_state_error_n"] == pytest.approx(10.0, abs=0.1)
    assert m["settling_time_s"] is None  # still leaving the ±20 N band at the end
    metrics = {**m, "f_r_n": 1000.0, "sensor_noise_n": 0.0}
    assert passes(metrics) and not steady(metrics)


def test_penetrated_start_overshoot_is_the_undershoot_below_the_set_point() -> None:
    f = np.concatenate(
        [np.linspace(2100.0, 900.0, 1000), np.linspace(900.0, 1000.0, 1000), np.full(2000, 1000.0)]
    )
    m = force_metrics(_trace(f))
    assert m["overshoot_n"] == pytest.approx(100.0)
    assert m["time_to_contact_s"] == 0.0


def test_contact_threshold_ignores_sensor_noise() -> None:
    rng = np.random.default_rng(0)
    f = np.clip(rng.uniform(-10.0, 10.0, 4000), 0.0, None)
    f[3000:] += 500.0
    m = force_metrics(_trace(f, f_r=500.0, noise=10.0))
    assert m["time_to_contact_s"] == pytest.approx(3000 * CONTROL_PERIOD)


def test_metrics_nest_as_modifier_stiffness_start(tmp_path: Path) -> None:
    tree = nest({("integral", "70000", "touching"): {"a": 1.0}, ("integral", "7000", "gap_7cm"): {"a": 2.0}})
    path = tmp_path / "metrics.json"
    path.write_text(json.dumps(tree))
    assert json.loads(path.read_text()) == {
        "integral": {"70000": {"touching": {"a": 1.0}}, "7000": {"gap_7cm": {"a": 2.0}}}
    }
