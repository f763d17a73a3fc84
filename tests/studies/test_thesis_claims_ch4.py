"""Chapter 4.3's stated results (the impedance claims of ``src/hydro/studies/claims_ch4.yaml``) on the
closed loop: the study's cases the claims read, each run once per module, then one test per claim (a
claim with a ``measured_miss`` is a strict expected failure)."""

from __future__ import annotations

import pytest

from hydro.studies import claims as thesis
from hydro.studies.cases import run_cases
from hydro.studies.impedance import claim_measurements, study_cases

CLAIMS = thesis.load_claims("4", "impedance")


def _param(claim: thesis.Claim) -> object:
    marks = [pytest.mark.xfail(strict=True, reason=claim.measured_miss)] if claim.measured_miss else []
    return pytest.param(claim, id=claim.id, marks=marks)


@pytest.fixture(scope="module")
def measured(tmp_path_factory: pytest.TempPathFactory) -> thesis.Measurements:
    wanted = set().union(*(thesis.cases_of(c.check) for c in CLAIMS))
    cases = [case for case in study_cases() if case.key[0] in wanted]
    assert {case.key[0] for case in cases} == wanted
    flat = run_cases(cases, tmp_path_factory.mktemp("impedance"), workers=2, figures=False, progress=False)
    return claim_measurements({key[0]: metrics for key, metrics in flat.items()})


@pytest.mark.slow
@pytest.mark.parametrize("claim", [_param(c) for c in CLAIMS])
def test_chapter_4_impedance_claim(claim: thesis.Claim, measured: thesis.Measurements) -> None:
    holds, value = thesis.decide(measured, claim.check)
    assert holds, f"{claim.source}: «{claim.thesis}» — {claim.metric}; measured: {value}"
