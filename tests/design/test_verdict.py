"""Verdicts from the physics: the hunting band is one joint-2 encoder count at the tool on the plate's
stiffness (or 2 % of f_r), contact loss cannot be faked by sensor noise, limits mean saturation."""

from __future__ import annotations

import dataclasses
from typing import Any

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.design import scenario_api
from hydro.design.verdict import count_at_tool, judge
from hydro.impedance.joint_setpoint import JOINT_LIMIT

T = CONTROL_PERIOD
F_R = 1000.0


@pytest.fixture(scope="module")
def scenario() -> Any:
    return scenario_api.load_scenario(scenario_api.BENCHMARK)


def _result(f: np.ndarray, *, noise: float = 0.0, **changes: Any) -> Any:
    n = f.size
    t = np.arange(n) * T
    x = 0.13 + f / 70_000.0
    values: dict[str, Any] = {
        "t": t,
        "f": f,
        "f_r": np.full(n, F_R),
        "f_ref": np.full(n, F_R),
        "x": x,
        "x_r": x + 0.01,
        "x_d": x,
        "p": np.zeros((n, 3)),
        "reference": np.zeros((n, 3)),
        "q": np.zeros((n, 3)),
        "q_d": np.zeros((n, 3)),
        "u": np.zeros((n, 3)),
        "x_e_hat": np.full(n, np.nan),
        "k_e_hat": np.full(n, np.nan),
        "status": np.zeros(n, dtype=np.int64),
        "x_e": 0.13,
        "k_e": 70_000.0,
        "sensor_noise": noise,
        "settle_from": 0.0,
    }
    values.update(changes)
    return scenario_api.ScenarioResult(**values)


def _settle(amplitude: float, final: float = F_R, n: int = 5000) -> np.ndarray:
    """A 1 s ramp to ``final``, then a 1 Hz limit cycle of ``amplitude`` (half peak-to-peak)."""
    t = np.arange(n) * T
    return np.where(t < 1.0, final * t, final + amplitude * np.sin(2 * np.pi * t))


def _judge(scenario: Any, f: np.ndarray, k_e: float = 70_000.0, **changes: Any) -> dict[str, Any]:
    s = dataclasses.replace(scenario, plate=dataclasses.replace(scenario.plate, k_e=k_e))
    result = _result(f, **changes)
    return judge(s, result, dict(result.metrics()))


def test_one_count_at_the_tool_is_the_encoder_step_through_the_arm(scenario: Any) -> None:
    from hydro.plant import load_params
    from hydro.plant.kinematics import forward_kinematics

    params = load_params(None)
    q0 = scenario_api.start_joints(scenario, params.a2)
    step = np.array([0.0, params.encoder_resolution[1], 0.0])
    moved = forward_kinematics(q0 + step, params.a2) - forward_kinematics(q0, params.a2)
    assert count_at_tool(scenario) == pytest.approx(abs(moved[2]), rel=1e-3)  # the force axis is z
    assert count_at_tool(scenario) == pytest.approx(0.63e-3, abs=0.02e-3)  # 0.028° at ≈ 1.29 m


def test_the_hunting_band_is_one_count_on_stiff_plates_and_two_percent_on_soft_ones(scenario: Any) -> None:
    count_70k = 70_000.0 * count_at_tool(scenario)  # ≈ 44 N > 2 % of 1000 N
    within = _judge(scenario, _settle(0.9 * count_70k))
    beyond = _judge(scenario, _settle(1.1 * count_70k))
    assert (within["verdict"], beyond["verdict"]) == ("regulated", "hunting")
    assert within["hunting_band_n"] == pytest.approx(count_70k)
    # on 7 000 N/m one count is ≈ 4.4 N: the band is 2 % of f_r, so ±30 N is hunting there
    soft = _judge(scenario, _settle(30.0), k_e=7_000.0)
    assert soft["hunting_band_n"] == pytest.approx(0.02 * F_R)
    assert soft["verdict"] == "hunting"


def test_a_bounce_is_lost_contact_and_noise_alone_is_not(scenario: Any) -> None:
    f = _settle(5.0)
    f[2000] = 0.0  # one sample off the plate at 4 s
    lost = _judge(scenario, f)
    assert lost["verdict"] == "lost contact"
    assert lost["lost_contact_at_s"] == pytest.approx(4.0)
    # touching start under ±10 N noise: the measured force dips to the 11 N threshold while the true force
    # is still a few newtons; that is not a loss of contact
    rng = np.random.default_rng(0)
    noisy = _settle(5.0) + rng.uniform(-10.0, 10.0, 5000)
    assert _judge(scenario, np.maximum(noisy, 0.0), noise=10.0)["verdict"] == "regulated"


def test_no_contact_offset_divergence_and_saturation(scenario: Any) -> None:
    assert _judge(scenario, np.zeros(5000))["verdict"] == "no contact"
    offset = _judge(scenario, _settle(5.0, final=0.95 * F_R))
    assert offset["verdict"] == "offset"
    f = _settle(5.0)
    runaway = _result(f).x + 1.5  # the reference 1.5 m beyond the tool: more than the arm's stroke
    assert _judge(scenario, f, x_r=runaway)["verdict"] == "diverged"
    bad = f.copy()
    bad[-1] = np.nan
    assert _judge(scenario, bad)["verdict"] == "diverged"
    status = np.zeros(5000, dtype=np.int64)
    status[-500:] = JOINT_LIMIT  # the final window (last 10 % = 1 s) all clamped
    assert _judge(scenario, f, status=status)["verdict"] == "saturated"
    u = np.zeros((5000, 3))
    u[-400:, 1] = 3.0  # 80 % of the final window at +3 V
    assert _judge(scenario, f, u=u)["verdict"] == "saturated"
    u[-400:, 1] = 2.9  # below the valve limit
    assert _judge(scenario, f, u=u)["verdict"] == "regulated"


def test_the_peak_after_reaching_the_set_point_ignores_a_start_pressed_past_it(scenario: Any) -> None:
    t = np.arange(5000) * T
    from_above = np.where(t < 1.0, 2100.0 - 1100.0 * t, F_R + 5.0 * np.sin(2 * np.pi * t))
    judged = _judge(scenario, from_above)
    assert judged["peak_after_setpoint_n"] == pytest.approx(F_R + 5.0, abs=0.1)
    overshoot = _settle(5.0)
    overshoot[600] = 1700.0
    assert _judge(scenario, overshoot)["peak_after_setpoint_n"] == 1700.0
