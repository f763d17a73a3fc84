"""Chapter 5's stated simulation results (``src/hydro/studies/claims_ch5.yaml``) on the closed loop.

Every case the claims read is run once per test session (20 s each, the thesis's gains; the identification
30 s), on two worker processes, exactly as ``hydro study force`` runs it; each claim is then one test. A
claim that does not hold on this plant carries its measured reason in the YAML (``measured_miss``) and is a
strict expected failure here: it fails the suite the day it starts to hold, so that its entry is revisited.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from hydro.base.clock import CONTROL_PERIOD
from hydro.studies import claims as thesis
from hydro.studies import series
from hydro.studies.force import measure_thesis_cases, thesis_cases

CLAIMS = thesis.load_claims("5")


def _param(claim: thesis.Claim) -> object:
    marks = [pytest.mark.xfail(strict=True, reason=claim.measured_miss)] if claim.measured_miss else []
    return pytest.param(claim, id=claim.id, marks=marks)


@pytest.fixture(scope="session")
def measured(tmp_path_factory: pytest.TempPathFactory) -> thesis.Measurements:
    out: Path = tmp_path_factory.mktemp("thesis_cases")
    return measure_thesis_cases(out, workers=2)


@pytest.mark.slow
@pytest.mark.parametrize("claim", [_param(c) for c in CLAIMS])
def test_chapter_5_claim(claim: thesis.Claim, measured: thesis.Measurements) -> None:
    holds, value = thesis.decide(measured, claim.check)
    assert holds, f"{claim.source}: «{claim.thesis}» — {claim.metric}; measured: {value}"


def test_every_case_a_claim_reads_is_defined_and_builds() -> None:
    specs = thesis.case_specs("5")
    for claim in CLAIMS:
        assert thesis.cases_of(claim.check) <= set(specs), claim.id
    assert len(thesis_cases()) == len(specs)  # every case is a valid scenario
    for number, names in thesis.figure_cases("5").items():
        assert set(names) <= set(specs), number


def test_every_claim_cites_the_thesis_and_every_miss_its_measurement() -> None:
    for claim in CLAIMS:
        assert claim.source and claim.thesis and claim.metric, claim.id
        assert claim.check["kind"] in thesis.CHECKS, claim.id
        if claim.measured_miss is not None:
            assert "measured" in claim.measured_miss, claim.id


@pytest.mark.xfail(
    strict=True,
    reason="measured at 712be0d: 47 of 61 (77 %) hold with issue 26's checks as the thesis words them "
    "(γ2's transient and steady state, β2's 'significantly', the approach's overshoot, Γ × 10 beyond the "
    "plate's hunting band); issue 15's bar stands and this fails the day it is met again",
)
def test_at_least_80_percent_of_chapter_5_holds() -> None:
    """Issue 15's bar. The strict expected failures keep the count honest: a listed miss that holds, or a
    claim that stops holding, fails its own test."""
    holding = sum(c.measured_miss is None for c in CLAIMS)
    assert holding >= 0.8 * len(CLAIMS), f"{holding} of {len(CLAIMS)}"


# --- the metrics the checks read, on constructed series ----------------------------------------------------


class Series:
    def __init__(self, f: np.ndarray, dt: float = CONTROL_PERIOD, f_r: float = 1000.0) -> None:
        self.t = np.arange(f.size) * dt
        self.f = f
        self.f_r = np.full(f.size, f_r)
        self.sensor_noise = 0.0


def test_contact_is_lost_when_the_force_returns_to_zero_after_touching() -> None:
    bounce = np.concatenate((np.zeros(10), np.full(10, 500.0), np.zeros(5), np.full(10, 900.0)))
    assert series.loses_contact(Series(bounce)) is True  # type: ignore[arg-type]
    assert series.contact_losses(Series(bounce)) == 1  # type: ignore[arg-type]
    assert series.loses_contact(Series(np.concatenate((np.zeros(10), np.full(20, 800.0))))) is False  # type: ignore[arg-type]
    assert series.loses_contact(Series(np.zeros(30))) is None  # type: ignore[arg-type]


def test_rise_time_is_the_first_sample_at_90_percent() -> None:
    f = np.linspace(0.0, 1000.0, 1001)
    assert series.rise_time(Series(f)) == pytest.approx(900 * CONTROL_PERIOD)  # type: ignore[arg-type]
    assert series.rise_time(Series(np.full(10, 100.0))) is None  # type: ignore[arg-type]


def test_oscillation_finds_a_burst_the_final_window_misses() -> None:
    t = np.arange(10_000) * CONTROL_PERIOD  # 20 s
    f = 1000.0 + np.where((t > 11.0) & (t < 13.0), 50.0 * np.sin(2 * np.pi * 3.0 * t), 0.0)
    assert series.oscillation_n(Series(f)) == pytest.approx(50.0, rel=0.01)  # type: ignore[arg-type]
    assert series.oscillation_hz(Series(1000.0 + 10.0 * np.sin(2 * np.pi * 3.0 * t + 0.1))) == pytest.approx(
        3.0, rel=0.02
    )  # type: ignore[arg-type]


def test_compare_counts_a_rise_that_never_came_as_late() -> None:
    m = thesis.Measurements(
        metrics={"a": {"f_r_n": 1000.0, "rise_time_s": None}, "b": {"f_r_n": 1000.0, "rise_time_s": 0.4}}
    )
    assert thesis.decide(
        m, {"kind": "compare", "case": "a", "other": "b", "metric": "rise_time_s", "op": ">"}
    )[0]
    assert not thesis.decide(
        m, {"kind": "compare", "case": "a", "other": "b", "metric": "rise_time_s", "op": "<"}
    )[0]


def test_a_case_that_could_not_run_fails_its_check_saying_why() -> None:
    m = thesis.Measurements(metrics={"a": {"error": "cannot start"}})
    holds, text = thesis.decide(m, {"kind": "below", "case": "a", "metric": "overshoot_n", "limit": 1.0})
    assert not holds and "cannot start" in text
