"""The in-process force loop: the fused loop computes what the runner + impedance controller compute,
and a scenario run is deterministic (same file → bit-identical time series)."""

from __future__ import annotations

from dataclasses import fields, replace
from pathlib import Path

import numpy as np
import pytest

from hydro.base.paths import SCENARIOS
from hydro.loops.build import run_scenario
from hydro.modifiers.registry import MODIFIERS
from hydro.scenario.events import EventSpec
from hydro.scenario.result import ScenarioResult
from hydro.scenario.spec import ModifierSpec, Scenario, load_scenario


def _noisy_stiff_plate_touching() -> Scenario:
    """The indirect adaptive experiment on 42 000 N/m (±10 N noise, experiment gains), started touching the
    plate as these tests were written for (the experiment starts 0.5 cm above it): the short runs below
    need contact from the first sample."""
    scenario = load_scenario(SCENARIOS / "experiment_indirect_adaptive_42k.yaml")
    return scenario.with_(plant=replace(scenario.plant, start="touching", start_gap=None))


def _equal(a: ScenarioResult, b: ScenarioResult) -> list[str]:
    return [
        f.name
        for f in fields(ScenarioResult)
        if not np.array_equal(np.asarray(getattr(a, f.name)), np.asarray(getattr(b, f.name)), equal_nan=True)
    ]


def test_fused_loop_equals_runner_with_impedance_source() -> None:
    scenario = load_scenario(SCENARIOS / "benchmark.yaml").with_(
        duration=0.4, events=(EventSpec(t=0.2, k_e=140_000.0),)
    )
    assert _equal(run_scenario(scenario, "fused"), run_scenario(scenario, "runner")) == []


def test_fused_loop_equals_runner_on_a_moving_reference() -> None:
    scenario = load_scenario(SCENARIOS / "interrupted_circle.yaml").with_(duration=1.2)
    assert _equal(run_scenario(scenario, "fused"), run_scenario(scenario, "runner")) == []


def test_two_runs_with_sensor_noise_are_identical(tmp_path: Path) -> None:
    scenario = _noisy_stiff_plate_touching().with_(duration=0.3)
    first = run_scenario(scenario)
    again = ScenarioResult.load_npz(run_scenario(scenario).save_npz(tmp_path / "run.npz"))
    assert _equal(first, again) == []
    assert np.ptp(first.f[first.f > 0]) > 0.0  # the noise is on, so identity is not trivial


@pytest.mark.parametrize("name", sorted(MODIFIERS))
def test_fused_loop_equals_runner_for_every_modifier(name: str) -> None:
    """The compiled loop runs each modifier's compiled tick in place of its ``step``: the same floats,
    with sensor noise and a plate event on (off-line identification shortened so that it identifies,
    and regulates, within the run: 0.4 s phases, identified at 0.8 s; with 0.2 s phases the probe's force
    has not settled from the filter's switch-on step of x_r, the load phase reads less force than the
    probe, and the identification fails — held on the probe reference, no estimate)."""
    parameters = {"phase_duration": 0.4, "average_window": 0.1} if name == "offline_identification" else {}
    if name == "known_environment":
        parameters = {"x_e": 0.13, "k_e": 70_000.0}
    scenario = _noisy_stiff_plate_touching().with_(
        duration=1.1 if name == "offline_identification" else 0.8,
        modifier=ModifierSpec(name, parameters),
        events=(EventSpec(t=0.5, k_e=60_000.0),),
    )
    fused, runner = run_scenario(scenario, "fused"), run_scenario(scenario, "runner")
    assert _equal(fused, runner) == []
    if name == "offline_identification":
        assert np.isfinite(fused.k_e_hat[-1])  # identified within the run: the service path was taken
