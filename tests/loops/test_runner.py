"""The in-process closed-loop runner (wired to a stand-in plant; the Unimate runs are in
tests/loops/test_position.py)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.control.controller import DEFAULT_RESOLUTION, JointControllers
from hydro.control.setpoints import benchmark
from hydro.loops.runner import RunResult, Trajectory, run

from .toy_plant import ToyPlant

DT = CONTROL_PERIOD


def closed_loop(law: str = "npi") -> RunResult:
    bench = benchmark("small_step_ramp", DT)
    plant = ToyPlant(DEFAULT_RESOLUTION)
    plant.reset(np.zeros(3))
    source = Trajectory.hold_except(np.zeros(3), 1, bench.q_d, bench.qd_d, bench.qdd_d)
    return run(plant, JointControllers(law, DT), source, len(source), DT)


def test_two_runs_are_identical() -> None:
    a, b = closed_loop(), closed_loop()
    for name in ("q", "u", "qd_est", "integral"):
        np.testing.assert_array_equal(getattr(a, name), getattr(b, name))


def test_the_command_at_t_k_is_computed_from_the_sample_at_t_k() -> None:
    r = closed_loop("p")
    g = JointControllers("p", DT).gains[1]
    np.testing.assert_allclose(r.u[:, 1], np.clip(g.k_p * (r.q_d[:, 1] - r.q[:, 1]), -3, 3))
    np.testing.assert_allclose(r.t, np.arange(len(r.t)) * DT, atol=1e-9)


def test_an_outer_loop_can_supply_setpoints_from_the_measurement() -> None:
    seen: list[float] = []

    def outer(k: int, t: float, m: object) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        seen.append(t)
        return np.array([0.0, math.radians(0.5), 0.0]), np.zeros(3), np.zeros(3)

    plant = ToyPlant(DEFAULT_RESOLUTION)
    r = run(plant, JointControllers("npi", DT), outer, 1000, DT)
    assert seen == list(r.t)
    assert abs(math.degrees(r.q[-1, 1]) - 0.5) <= 0.05


def test_results_round_trip_through_npz_and_csv(tmp_path: Path) -> None:
    r = closed_loop()
    back = RunResult.load_npz(r.save_npz(tmp_path / "run.npz"))
    np.testing.assert_array_equal(back.u, r.u)
    lines = r.save_csv(tmp_path / "run.csv").read_text().splitlines()
    assert lines[0].startswith("t,q_d_1,q_d_2,q_d_3")
    assert len(lines) == len(r.t) + 1


def test_mismatched_period_is_refused() -> None:
    with pytest.raises(ValueError, match=r"controllers\.dt must equal"):
        run(
            ToyPlant(DEFAULT_RESOLUTION),
            JointControllers("p", 0.001),
            lambda k, t, m: (np.zeros(3),) * 3,
            10,
            DT,
        )
